/* SPDX-License-Identifier: MIT */
/**
 * @file test_mcu_gpio.c
 * @brief The STM32 GPIO/EXTI driver against simulated GPIO ports and both EXTI designs (G4:
 *        SYSCFG_EXTICR and one pending register; G0: EXTICR in EXTI, RPR1/FPR1): outputs,
 *        edges timestamped in the handler, queueing, overruns, timeouts, line conflicts.
 */
#include <stdint.h>
#include <string.h>

#include "mcu_sim_clock.h"
#include "testlib.h"

#include "hal/hal_gpio.h"
#include "mcu_gpio.h"
#include "mcu_regs.h"

#define LINE(port, pin) ((uint32_t)(port)*16u + (pin))

typedef struct {
    uint32_t port[MCU_GPIO_PORTS][GPIO_NREGS];
    uint32_t exti[EXTI_G0_NREGS];
    uint32_t syscfg[SYSCFG_G4_NREGS];
    uint32_t level[MCU_GPIO_PORTS]; /* external levels of the input pins */
    mcu_exti_kind kind;
    mcu_sim_clock clock; /* now_us steps 1 us a read */
    int idle_calls;
    /* an edge the "hardware" raises while the CPU sleeps */
    int idle_edge_line, idle_edge_level, idle_edge_after;
    int defer_irq; /* 1: pend only; the test runs the handler */
    mcu_gpio *g;
} gsim;

static gsim G;
static mcu_gpio DRV;
static hal_gpio GP;

/* Port routed to EXTI line pin, per the part's mux (RM0440 SYSCFG_EXTICR: 4 bits per line;
 * RM0444 EXTI_EXTICR: 8 bits per line). */
static uint32_t routed_port(const gsim *s, uint32_t pin)
{
    if (s->kind == MCU_EXTI_G4) {
        return (s->syscfg[SYSCFG_G4_EXTICR1 + pin / 4u] >> (4u * (pin % 4u))) & 15u;
    }
    return (s->exti[EXTI_G0_EXTICR1 + pin / 4u] >> (8u * (pin % 4u))) & 255u;
}

static void refresh_idr(gsim *s)
{
    for (unsigned p = 0; p < MCU_GPIO_PORTS; p++) {
        uint32_t *r = s->port[p];
        if (r[GPIO_BSRR] != 0u) {
            r[GPIO_ODR] |= r[GPIO_BSRR] & 0xFFFFu;
            r[GPIO_ODR] &= ~(r[GPIO_BSRR] >> 16);
            r[GPIO_BSRR] = 0;
        }
        uint32_t idr = 0;
        for (uint32_t pin = 0; pin < 16u; pin++) {
            uint32_t mode = (r[GPIO_MODER] >> (2u * pin)) & 3u;
            uint32_t v =
                mode == GPIO_MODE_OUTPUT ? (r[GPIO_ODR] >> pin) & 1u : (s->level[p] >> pin) & 1u;
            idr |= v << pin;
        }
        r[GPIO_IDR] = idr;
    }
}

static void run_irq(gsim *s);

/* Drives an input pin from outside; the EXTI pends the edge as configured. */
static void drive(gsim *s, uint32_t line, int level)
{
    uint32_t p = line / 16u, pin = line % 16u, b = 1u << pin;
    int old = (int)((s->level[p] >> pin) & 1u);
    s->level[p] = level ? (s->level[p] | b) : (s->level[p] & ~b);
    refresh_idr(s);
    if (old == level || routed_port(s, pin) != p) {
        return;
    }
    int rising = level != 0;
    uint32_t imr;
    if (s->kind == MCU_EXTI_G4) {
        if ((rising && (s->exti[EXTI_G4_RTSR1] & b)) || (!rising && (s->exti[EXTI_G4_FTSR1] & b))) {
            s->exti[EXTI_G4_PR1] |= b;
        }
        imr = s->exti[EXTI_G4_IMR1];
    } else {
        if (rising && (s->exti[EXTI_G0_RTSR1] & b)) {
            s->exti[EXTI_G0_RPR1] |= b;
        }
        if (!rising && (s->exti[EXTI_G0_FTSR1] & b)) {
            s->exti[EXTI_G0_FPR1] |= b;
        }
        imr = s->exti[EXTI_G0_IMR1];
    }
    if ((imr & b) && !s->defer_irq) {
        run_irq(s);
    }
}

/* Runs the handler with write-1-to-clear pending registers: RAM keeps what the handler
 * wrote (W) over the pending bits (P); the hardware would then hold P & ~W. */
static void run_irq(gsim *s)
{
    const uint32_t regs[3] = {EXTI_G4_PR1, EXTI_G0_RPR1, EXTI_G0_FPR1};
    uint32_t before[3] = {0, 0, 0};
    const unsigned lo = s->kind == MCU_EXTI_G4 ? 0u : 1u; /* G4: PR1; G0: RPR1 and FPR1 */
    const unsigned hi = s->kind == MCU_EXTI_G4 ? 1u : 3u;
    for (unsigned i = lo; i < hi; i++) {
        before[i] = s->exti[regs[i]];
    }
    mcu_gpio_exti_irq(s->g);
    for (unsigned i = lo; i < hi; i++) {
        uint32_t w = s->exti[regs[i]];
        CHECK((w & ~before[i]) == 0u, "handler wrote 1 to a line not pending");
        s->exti[regs[i]] = before[i] & ~w;
    }
}

static void idle(void *arg)
{
    gsim *s = arg;
    s->idle_calls++;
    s->clock.now += 10; /* asleep 10 us */
    if (s->idle_edge_line >= 0 && --s->idle_edge_after == 0) {
        drive(s, (uint32_t)s->idle_edge_line, s->idle_edge_level);
        s->idle_edge_line = -1;
    }
}

static void setup(mcu_exti_kind kind)
{
    memset(&G, 0, sizeof G);
    G.clock.step = 1;
    G.kind = kind;
    G.idle_edge_line = -1;
    G.g = &DRV;
    mcu_gpio_config cfg;
    memset(&cfg, 0, sizeof cfg);
    for (unsigned p = 0; p < MCU_GPIO_PORTS - 1u; p++) { /* port F absent */
        cfg.port[p] = G.port[p];
    }
    cfg.exti = G.exti;
    cfg.syscfg = G.syscfg;
    cfg.kind = kind;
    cfg.clock.ops = &mcu_sim_clock_ops;
    cfg.clock.ctx = &G.clock;
    cfg.idle = idle;
    cfg.arg = &G;
    CHECK(mcu_gpio_init(&DRV, &cfg, &GP) == HAL_OK, "init");
}

/* What is still pending after the handler (run_irq applies write-1-to-clear). */
static uint32_t pending_after_irq(const gsim *s)
{
    return s->kind == MCU_EXTI_G4 ? s->exti[EXTI_G4_PR1]
                                  : (s->exti[EXTI_G0_RPR1] | s->exti[EXTI_G0_FPR1]);
}

/* After an edge request: the driver cleared stale pending bits of the line by writing 1
 * (W1C); the simulation applies the clear. */
static void request_cleared(uint32_t pin)
{
    uint32_t b = 1u << pin;
    if (G.kind == MCU_EXTI_G4) {
        CHECK(G.exti[EXTI_G4_PR1] == b, "PR1 written 0x%X", G.exti[EXTI_G4_PR1]);
        G.exti[EXTI_G4_PR1] = 0;
    } else {
        CHECK(G.exti[EXTI_G0_RPR1] == b && G.exti[EXTI_G0_FPR1] == b, "RPR1/FPR1 written");
        G.exti[EXTI_G0_RPR1] = 0;
        G.exti[EXTI_G0_FPR1] = 0;
    }
}

static void test_outputs(void)
{
    setup(MCU_EXTI_G4);
    uint32_t rst = LINE(1, 2); /* PB2 */
    CHECK(hal_gpio_request_output(&GP, rst, 1) == HAL_OK, "request");
    CHECK(((G.port[1][GPIO_MODER] >> 4) & 3u) == GPIO_MODE_OUTPUT, "MODER output");
    CHECK(G.port[1][GPIO_BSRR] == (1u << 2), "initial high through BSRR");
    CHECK(!(G.port[1][GPIO_OTYPER] & (1u << 2)), "push-pull");
    CHECK(hal_gpio_request_output(&GP, rst, 0) == HAL_ERR_STATE, "twice");
    CHECK(hal_gpio_set(&GP, rst, 0) == HAL_OK && G.port[1][GPIO_BSRR] == (1u << 18), "low");
    refresh_idr(&G);
    uint8_t lv = 9;
    CHECK(hal_gpio_get(&GP, rst, &lv) == HAL_OK && lv == 0, "reads back %u", lv);
    CHECK(hal_gpio_set(&GP, rst, 1) == HAL_OK && G.port[1][GPIO_BSRR] == (1u << 2), "high");
    CHECK(hal_gpio_request_output(&GP, LINE(5, 0), 1) == HAL_ERR_NO_DEVICE, "no port F");
    CHECK(hal_gpio_request_output(&GP, MCU_GPIO_LINES, 1) == HAL_ERR_NO_DEVICE, "line 96");
    CHECK(hal_gpio_release(&GP, rst) == HAL_OK, "release");
    CHECK(((G.port[1][GPIO_MODER] >> 4) & 3u) == GPIO_MODE_INPUT, "released to input");
    CHECK(hal_gpio_set(&GP, rst, 1) == HAL_ERR_STATE, "set after release");
    CHECK(hal_gpio_release(&GP, rst) == HAL_ERR_STATE, "release twice");
    CHECK(hal_gpio_request_input(&GP, rst, HAL_EDGE_NONE) == HAL_OK, "plain input");
    CHECK(hal_gpio_set(&GP, rst, 1) == HAL_ERR_STATE, "set on an input");
    G.level[1] = 1u << 2;
    refresh_idr(&G);
    CHECK(hal_gpio_get(&GP, rst, &lv) == HAL_OK && lv == 1, "input level");
    CHECK(hal_gpio_get(&GP, LINE(1, 3), &lv) == HAL_ERR_STATE, "get not requested");
}

static void edges_common(mcu_exti_kind kind)
{
    setup(kind);
    uint32_t drdy = LINE(1, 7); /* PB7 */
    CHECK(hal_gpio_request_input(&GP, drdy, HAL_EDGE_RISING) == HAL_OK, "request");
    request_cleared(7);
    if (kind == MCU_EXTI_G4) {
        CHECK(((G.syscfg[SYSCFG_G4_EXTICR1 + 1] >> 12) & 15u) == 1u, "SYSCFG_EXTICR2 port B");
        CHECK(G.exti[EXTI_G4_RTSR1] == (1u << 7) && G.exti[EXTI_G4_FTSR1] == 0u, "RTSR only");
        CHECK(G.exti[EXTI_G4_IMR1] == (1u << 7), "IMR1");
    } else {
        CHECK(((G.exti[EXTI_G0_EXTICR1 + 1] >> 24) & 255u) == 1u, "EXTI_EXTICR2 port B");
        CHECK(G.exti[EXTI_G0_RTSR1] == (1u << 7) && G.exti[EXTI_G0_FTSR1] == 0u, "RTSR only");
        CHECK(G.exti[EXTI_G0_IMR1] == (1u << 7), "IMR1");
    }
    uint64_t stamps[3];
    for (int i = 0; i < 3; i++) {
        G.clock.now += 1000;
        stamps[i] = G.clock.now;
        drive(&G, drdy, 1);
        CHECK(pending_after_irq(&G) == 0u, "handler cleared the pending bit");
        drive(&G, drdy, 0); /* falling: not enabled, nothing pends */
    }
    for (int i = 0; i < 3; i++) {
        hal_gpio_event ev = {0};
        CHECK(hal_gpio_wait_edge(&GP, drdy, HAL_EDGE_RISING, 0, &ev) == HAL_OK, "event %d", i);
        CHECK(ev.edge == HAL_EDGE_RISING, "rising");
        CHECK(ev.timestamp_us == stamps[i], "stamp %llu, edge at %llu",
              (unsigned long long)ev.timestamp_us, (unsigned long long)stamps[i]);
    }
    hal_gpio_event ev = {0};
    CHECK(hal_gpio_wait_edge(&GP, drdy, HAL_EDGE_FALLING, 100, &ev) == HAL_ERR_STATE,
          "falling not requested");
    CHECK(hal_gpio_wait_edge(&GP, LINE(1, 8), HAL_EDGE_RISING, 100, &ev) == HAL_ERR_STATE,
          "line not requested");
    /* timeout with sleeps */
    uint64_t t0 = G.clock.now;
    CHECK(hal_gpio_wait_edge(&GP, drdy, HAL_EDGE_RISING, 200, &ev) == HAL_ERR_TIMEOUT, "timeout");
    CHECK(G.clock.now - t0 >= 200 && G.clock.now - t0 < 230, "after %llu us",
          (unsigned long long)(G.clock.now - t0));
    CHECK(G.idle_calls >= 10, "slept %d times", G.idle_calls);
    /* an edge while asleep */
    G.idle_edge_line = (int)drdy;
    G.idle_edge_level = 1;
    G.idle_edge_after = 3;
    CHECK(hal_gpio_wait_edge(&GP, drdy, HAL_EDGE_RISING, 1000000, &ev) == HAL_OK, "woken");
    CHECK(ev.timestamp_us >= t0 + 200, "stamped in the handler");
    /* the clock fails */
    mcu_sim_clock_fail_after(&G.clock, 0);
    CHECK(hal_gpio_wait_edge(&GP, drdy, HAL_EDGE_RISING, 10, &ev) == HAL_ERR_IO, "clock");
}

static void test_edges_g4(void)
{
    edges_common(MCU_EXTI_G4);
}

static void test_edges_g0(void)
{
    edges_common(MCU_EXTI_G0);
}

static void both_common(mcu_exti_kind kind)
{
    setup(kind);
    uint32_t l = LINE(0, 12); /* PA12: EXTI15_10 on the G4, EXTI4_15 on the G0 */
    CHECK(hal_gpio_request_input(&GP, l, HAL_EDGE_BOTH) == HAL_OK, "request");
    request_cleared(12);
    G.clock.now = 500;
    drive(&G, l, 1);
    G.clock.now = 700;
    drive(&G, l, 0);
    hal_gpio_event ev;
    CHECK(hal_gpio_wait_edge(&GP, l, HAL_EDGE_BOTH, 0, &ev) == HAL_OK &&
              ev.edge == HAL_EDGE_RISING && ev.timestamp_us == 500u,
          "rising at 500");
    CHECK(hal_gpio_wait_edge(&GP, l, HAL_EDGE_BOTH, 0, &ev) == HAL_OK &&
              ev.edge == HAL_EDGE_FALLING && ev.timestamp_us == 700u,
          "falling at 700");
    /* waiting for falling discards a queued rising edge */
    drive(&G, l, 1);
    G.clock.now = 900;
    drive(&G, l, 0);
    CHECK(hal_gpio_wait_edge(&GP, l, HAL_EDGE_FALLING, 0, &ev) == HAL_OK &&
              ev.edge == HAL_EDGE_FALLING && ev.timestamp_us == 900u,
          "falling, rising discarded");
    CHECK(hal_gpio_wait_edge(&GP, l, HAL_EDGE_BOTH, 0, &ev) == HAL_ERR_TIMEOUT, "queue empty");
}

static void test_both_edges_g4(void)
{
    both_common(MCU_EXTI_G4);
}

static void test_both_edges_g0(void)
{
    both_common(MCU_EXTI_G0);
    /* G0 only: rising and falling pended before the handler ran; the level (low now) says
     * the rising came first. */
    uint32_t l = LINE(0, 12);
    G.defer_irq = 1;
    G.clock.now = 2000;
    drive(&G, l, 1);
    drive(&G, l, 0);
    run_irq(&G);
    hal_gpio_event a = {0}, b = {0};
    CHECK(hal_gpio_wait_edge(&GP, l, HAL_EDGE_BOTH, 0, &a) == HAL_OK &&
              hal_gpio_wait_edge(&GP, l, HAL_EDGE_BOTH, 0, &b) == HAL_OK,
          "two events");
    CHECK(a.edge == HAL_EDGE_RISING && b.edge == HAL_EDGE_FALLING, "order %d %d", a.edge, b.edge);
}

static void test_overrun(void)
{
    setup(MCU_EXTI_G0);
    uint32_t l = LINE(2, 0); /* PC0 */
    CHECK(hal_gpio_request_input(&GP, l, HAL_EDGE_RISING) == HAL_OK, "request");
    request_cleared(0);
    for (int i = 0; i < 10; i++) {
        G.clock.now = 100u * (unsigned)(i + 1);
        drive(&G, l, 1);
        drive(&G, l, 0);
    }
    CHECK(mcu_gpio_overruns(&DRV) == 2u, "overruns %u", mcu_gpio_overruns(&DRV));
    hal_gpio_event ev;
    CHECK(hal_gpio_wait_edge(&GP, l, HAL_EDGE_RISING, 0, &ev) == HAL_OK && ev.timestamp_us == 300u,
          "oldest kept is the third: %llu", (unsigned long long)ev.timestamp_us);
    int n = 1;
    while (hal_gpio_wait_edge(&GP, l, HAL_EDGE_RISING, 0, &ev) == HAL_OK) {
        n++;
    }
    CHECK(n == (int)MCU_GPIO_QUEUE, "%d queued", n);
    CHECK(ev.timestamp_us == 1000u, "newest last");
    CHECK(mcu_gpio_overruns(NULL) == 0u, "NULL");
}

static void test_exti_conflicts(void)
{
    setup(MCU_EXTI_G4);
    CHECK(hal_gpio_request_input(&GP, LINE(0, 7), HAL_EDGE_RISING) == HAL_OK, "PA7");
    request_cleared(7);
    CHECK(hal_gpio_request_input(&GP, LINE(1, 7), HAL_EDGE_RISING) == HAL_ERR_UNSUPPORTED,
          "PB7 shares EXTI7");
    CHECK(hal_gpio_request_input(&GP, LINE(1, 7), HAL_EDGE_NONE) == HAL_OK, "plain input fine");
    CHECK(hal_gpio_release(&GP, LINE(1, 7)) == HAL_OK, "release PB7");
    CHECK(hal_gpio_release(&GP, LINE(0, 7)) == HAL_OK, "release PA7");
    CHECK(G.exti[EXTI_G4_IMR1] == 0u && G.exti[EXTI_G4_RTSR1] == 0u, "EXTI7 off");
    CHECK(hal_gpio_request_input(&GP, LINE(1, 7), HAL_EDGE_RISING) == HAL_OK, "PB7 now");
    request_cleared(7);
    /* an edge on PA7 is no longer routed */
    drive(&G, LINE(0, 7), 1);
    hal_gpio_event ev;
    CHECK(hal_gpio_wait_edge(&GP, LINE(1, 7), HAL_EDGE_RISING, 0, &ev) == HAL_ERR_TIMEOUT,
          "no event from PA7");
    /* a pending line nobody owns is counted and cleared */
    G.exti[EXTI_G4_PR1] = 1u << 3;
    run_irq(&G);
    CHECK(DRV.spurious == 1u, "spurious %u", DRV.spurious);
    CHECK(G.exti[EXTI_G4_PR1] == 0u, "cleared by writing 1");
}

static void test_irqn_and_args(void)
{
    /* RM0440 vector table: EXTI0..4 at 6..10, EXTI9_5 at 23, EXTI15_10 at 40; RM0444:
     * EXTI0_1 at 5, EXTI2_3 at 6, EXTI4_15 at 7. */
    static const int g4[16] = {6, 7, 8, 9, 10, 23, 23, 23, 23, 23, 40, 40, 40, 40, 40, 40};
    static const int g0[16] = {5, 5, 6, 6, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7, 7};
    for (uint32_t p = 0; p < 16u; p++) {
        CHECK(mcu_gpio_exti_irqn(MCU_EXTI_G4, p) == g4[p], "G4 pin %u", p);
        CHECK(mcu_gpio_exti_irqn(MCU_EXTI_G0, p) == g0[p], "G0 pin %u", p);
    }
    CHECK(mcu_gpio_exti_irqn(MCU_EXTI_G0, 16) == -1, "pin 16");
    setup(MCU_EXTI_G4);
    mcu_gpio_config cfg = DRV.cfg;
    mcu_gpio g2;
    hal_gpio out;
    cfg.syscfg = NULL;
    CHECK(mcu_gpio_init(&g2, &cfg, &out) == HAL_ERR_ARG, "G4 without SYSCFG");
    cfg.kind = MCU_EXTI_G0;
    CHECK(mcu_gpio_init(&g2, &cfg, &out) == HAL_OK, "G0 needs none");
    cfg.exti = NULL;
    CHECK(mcu_gpio_init(&g2, &cfg, &out) == HAL_ERR_ARG, "no EXTI");
    CHECK(mcu_gpio_init(NULL, &DRV.cfg, &out) == HAL_ERR_ARG, "NULL");
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_outputs),        TEST(test_edges_g4),      TEST(test_edges_g0),
        TEST(test_both_edges_g4),  TEST(test_both_edges_g0), TEST(test_overrun),
        TEST(test_exti_conflicts), TEST(test_irqn_and_args),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
