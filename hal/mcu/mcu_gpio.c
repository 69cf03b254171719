/* SPDX-License-Identifier: MIT */
/**
 * @file mcu_gpio.c
 * @brief STM32 GPIO lines and EXTI edge events (G4 and G0 EXTI designs).
 */
#include <stddef.h>

#include "mcu_cpu.h"
#include "mcu_gpio.h"
#include "mcu_regs.h"

static int bit_get(const uint8_t *bits, uint32_t line)
{
    return (int)(((uint32_t)bits[line / 8u] >> (line % 8u)) & 1u);
}

static void bit_put(uint8_t *bits, uint32_t line, int v)
{
    if (v) {
        bits[line / 8u] = (uint8_t)(bits[line / 8u] | (1u << (line % 8u)));
    } else {
        bits[line / 8u] = (uint8_t)(bits[line / 8u] & ~(1u << (line % 8u)));
    }
}

static volatile uint32_t *port_of(const mcu_gpio *g, uint32_t line)
{
    return line < MCU_GPIO_LINES ? g->cfg.port[line / 16u] : NULL;
}

static void set_mode(volatile uint32_t *port, uint32_t pin, uint32_t mode)
{
    port[GPIO_MODER] = (port[GPIO_MODER] & ~(3u << (2u * pin))) | (mode << (2u * pin));
}

/* Routes EXTI line pin to port (0 = A) and sets its edge triggers and mask. */
static void exti_setup(const mcu_gpio *g, uint32_t pin, uint32_t port, uint32_t edges)
{
    volatile uint32_t *e = g->cfg.exti;
    const uint32_t b = 1u << pin;
    if (g->cfg.kind == MCU_EXTI_G4) {
        volatile uint32_t *cr = &g->cfg.syscfg[SYSCFG_G4_EXTICR1 + pin / 4u];
        const uint32_t sh = 4u * (pin % 4u);
        *cr = (*cr & ~(15u << sh)) | (port << sh);
        e[EXTI_G4_RTSR1] =
            (edges & HAL_EDGE_RISING) ? (e[EXTI_G4_RTSR1] | b) : (e[EXTI_G4_RTSR1] & ~b);
        e[EXTI_G4_FTSR1] =
            (edges & HAL_EDGE_FALLING) ? (e[EXTI_G4_FTSR1] | b) : (e[EXTI_G4_FTSR1] & ~b);
        e[EXTI_G4_PR1] = b;
        e[EXTI_G4_IMR1] = edges != 0u ? (e[EXTI_G4_IMR1] | b) : (e[EXTI_G4_IMR1] & ~b);
    } else {
        volatile uint32_t *cr = &e[EXTI_G0_EXTICR1 + pin / 4u];
        const uint32_t sh = 8u * (pin % 4u);
        *cr = (*cr & ~(255u << sh)) | (port << sh);
        e[EXTI_G0_RTSR1] =
            (edges & HAL_EDGE_RISING) ? (e[EXTI_G0_RTSR1] | b) : (e[EXTI_G0_RTSR1] & ~b);
        e[EXTI_G0_FTSR1] =
            (edges & HAL_EDGE_FALLING) ? (e[EXTI_G0_FTSR1] | b) : (e[EXTI_G0_FTSR1] & ~b);
        e[EXTI_G0_RPR1] = b;
        e[EXTI_G0_FPR1] = b;
        e[EXTI_G0_IMR1] = edges != 0u ? (e[EXTI_G0_IMR1] | b) : (e[EXTI_G0_IMR1] & ~b);
    }
}

static hal_status gpio_request(void *ctx, uint32_t line, const hal_gpio_config *cfg)
{
    mcu_gpio *g = (mcu_gpio *)ctx;
    volatile uint32_t *port = port_of(g, line);
    const uint32_t pin = line % 16u;
    if (port == NULL) {
        return HAL_ERR_NO_DEVICE;
    }
    if (bit_get(g->requested, line)) {
        return HAL_ERR_STATE;
    }
    if (cfg->dir == HAL_GPIO_OUTPUT) {
        port[GPIO_BSRR] = cfg->initial ? (1u << pin) : (1u << (pin + 16u)); /* level first */
        port[GPIO_OTYPER] &= ~(1u << pin);                                  /* push-pull */
        set_mode(port, pin, GPIO_MODE_OUTPUT);
        bit_put(g->output, line, 1);
    } else {
        if (cfg->edges != HAL_EDGE_NONE) {
            mcu_gpio_exti_queue *q = &g->q[pin];
            if (q->used) {
                return HAL_ERR_UNSUPPORTED; /* EXTI line taken by another port */
            }
            mcu_cpu_irq_off();
            q->head = 0;
            q->count = 0;
            q->edges = (uint8_t)cfg->edges;
            q->line = (uint8_t)line;
            q->used = 1;
            mcu_cpu_irq_on();
        }
        set_mode(port, pin, GPIO_MODE_INPUT);
        if (cfg->edges != HAL_EDGE_NONE) {
            exti_setup(g, pin, line / 16u, (uint32_t)cfg->edges);
        }
        bit_put(g->output, line, 0);
    }
    bit_put(g->requested, line, 1);
    return HAL_OK;
}

static mcu_gpio_exti_queue *queue_of(mcu_gpio *g, uint32_t line)
{
    mcu_gpio_exti_queue *q = &g->q[line % 16u];
    return (q->used && q->line == line) ? q : NULL;
}

static hal_status gpio_release(void *ctx, uint32_t line)
{
    mcu_gpio *g = (mcu_gpio *)ctx;
    volatile uint32_t *port = port_of(g, line);
    mcu_gpio_exti_queue *q;
    if (port == NULL || !bit_get(g->requested, line)) {
        return HAL_ERR_STATE;
    }
    q = queue_of(g, line);
    if (q != NULL) {
        exti_setup(g, line % 16u, line / 16u, 0u);
        mcu_cpu_irq_off();
        q->used = 0;
        q->count = 0;
        mcu_cpu_irq_on();
    }
    set_mode(port, line % 16u, GPIO_MODE_INPUT); /* released: high impedance */
    bit_put(g->requested, line, 0);
    bit_put(g->output, line, 0);
    return HAL_OK;
}

static hal_status gpio_set(void *ctx, uint32_t line, uint8_t level)
{
    mcu_gpio *g = (mcu_gpio *)ctx;
    volatile uint32_t *port = port_of(g, line);
    const uint32_t pin = line % 16u;
    if (port == NULL || !bit_get(g->requested, line) || !bit_get(g->output, line)) {
        return HAL_ERR_STATE;
    }
    port[GPIO_BSRR] = level ? (1u << pin) : (1u << (pin + 16u));
    return HAL_OK;
}

static hal_status gpio_get(void *ctx, uint32_t line, uint8_t *level)
{
    mcu_gpio *g = (mcu_gpio *)ctx;
    volatile uint32_t *port = port_of(g, line);
    if (port == NULL || !bit_get(g->requested, line)) {
        return HAL_ERR_STATE;
    }
    *level = (uint8_t)((port[GPIO_IDR] >> (line % 16u)) & 1u);
    return HAL_OK;
}

static hal_status gpio_wait_edge(void *ctx, uint32_t line, hal_gpio_edge which, uint32_t timeout_us,
                                 hal_gpio_event *ev)
{
    mcu_gpio *g = (mcu_gpio *)ctx;
    mcu_gpio_exti_queue *q = NULL;
    uint64_t t0 = 0;
    hal_status st;
    if (line < MCU_GPIO_LINES && bit_get(g->requested, line)) {
        q = queue_of(g, line);
    }
    if (q == NULL || ((unsigned)q->edges & (unsigned)which) != (unsigned)which) {
        return HAL_ERR_STATE;
    }
    st = hal_clock_now_us(&g->cfg.clock, &t0);
    if (st != HAL_OK) {
        return st;
    }
    for (;;) {
        uint64_t now = 0;
        mcu_cpu_irq_off();
        if (q->count > 0u) {
            hal_gpio_event e = q->ev[q->head];
            q->head = (uint8_t)((q->head + 1u) % MCU_GPIO_QUEUE);
            q->count = (uint8_t)(q->count - 1u);
            mcu_cpu_irq_on();
            if (((unsigned)e.edge & (unsigned)which) != 0u) {
                *ev = e;
                return HAL_OK;
            }
            continue; /* the other kind: discarded */
        }
        st = hal_clock_now_us(&g->cfg.clock, &now);
        if (st != HAL_OK || now - t0 >= timeout_us) {
            mcu_cpu_irq_on();
            return st != HAL_OK ? st : HAL_ERR_TIMEOUT;
        }
        if (g->cfg.idle != NULL) {
            g->cfg.idle(g->cfg.arg);
        } else {
            mcu_cpu_wfi(); /* wakes on the pending EXTI or SysTick interrupt */
        }
        mcu_cpu_irq_on();
    }
}

static const struct hal_gpio_ops mcu_gpio_ops = {gpio_request, gpio_release, gpio_set, gpio_get,
                                                 gpio_wait_edge};

hal_status mcu_gpio_init(mcu_gpio *g, const mcu_gpio_config *cfg, hal_gpio *out)
{
    uint32_t i;
    if (g == NULL || cfg == NULL || out == NULL || cfg->exti == NULL || cfg->clock.ops == NULL ||
        (cfg->kind != MCU_EXTI_G4 && cfg->kind != MCU_EXTI_G0) ||
        (cfg->kind == MCU_EXTI_G4 && cfg->syscfg == NULL)) {
        return HAL_ERR_ARG;
    }
    g->cfg = *cfg;
    for (i = 0; i < MCU_GPIO_LINES / 8u; i++) {
        g->requested[i] = 0;
        g->output[i] = 0;
    }
    for (i = 0; i < 16u; i++) {
        g->q[i].head = 0;
        g->q[i].count = 0;
        g->q[i].used = 0;
        g->q[i].edges = 0;
        g->q[i].line = 0;
    }
    g->overruns = 0;
    g->spurious = 0;
    out->ops = &mcu_gpio_ops;
    out->ctx = g;
    return HAL_OK;
}

/* Queues one event (called with the line's queue owned by the handler). */
static void push(mcu_gpio *g, mcu_gpio_exti_queue *q, hal_gpio_edge edge, uint64_t t)
{
    uint32_t slot;
    if (q->count == MCU_GPIO_QUEUE) {
        q->head = (uint8_t)((q->head + 1u) % MCU_GPIO_QUEUE); /* drop the oldest */
        q->count = (uint8_t)(q->count - 1u);
        g->overruns = g->overruns + 1u;
    }
    slot = (q->head + (uint32_t)q->count) % MCU_GPIO_QUEUE;
    q->ev[slot].edge = edge;
    q->ev[slot].timestamp_us = t;
    q->count = (uint8_t)(q->count + 1u);
}

void mcu_gpio_exti_irq(mcu_gpio *g)
{
    volatile uint32_t *e = g->cfg.exti;
    uint32_t rise, fall, pin;
    uint64_t now = 0;
    (void)hal_clock_now_us(&g->cfg.clock, &now); /* on failure the events carry time 0 */
    if (g->cfg.kind == MCU_EXTI_G4) {
        uint32_t pend = e[EXTI_G4_PR1] & 0xFFFFu;
        e[EXTI_G4_PR1] = pend;
        rise = 0;
        fall = 0;
        for (pin = 0; pin < 16u; pin++) {
            const mcu_gpio_exti_queue *q = &g->q[pin];
            if ((pend & (1u << pin)) == 0u || !q->used) {
                continue;
            }
            /* both edges, one pending bit: the level tells */
            if (q->edges == HAL_EDGE_RISING ||
                (q->edges != HAL_EDGE_FALLING &&
                 ((g->cfg.port[q->line / 16u][GPIO_IDR] >> pin) & 1u) != 0u)) {
                rise |= 1u << pin;
            } else {
                fall |= 1u << pin;
            }
        }
        pend &= ~(rise | fall);
        g->spurious += (uint32_t)(pend != 0u);
    } else {
        rise = e[EXTI_G0_RPR1] & 0xFFFFu;
        fall = e[EXTI_G0_FPR1] & 0xFFFFu;
        e[EXTI_G0_RPR1] = rise;
        e[EXTI_G0_FPR1] = fall;
    }
    for (pin = 0; pin < 16u; pin++) {
        mcu_gpio_exti_queue *q = &g->q[pin];
        const uint32_t b = 1u << pin;
        int high;
        if (((rise | fall) & b) == 0u) {
            continue;
        }
        if (!q->used) {
            g->spurious = g->spurious + 1u;
            continue;
        }
        high = (int)((g->cfg.port[q->line / 16u][GPIO_IDR] >> pin) & 1u);
        if ((rise & b) && (fall & b)) {
            /* Both pended (G0) since the last handler run: the level gives the order. */
            push(g, q, high ? HAL_EDGE_FALLING : HAL_EDGE_RISING, now);
            push(g, q, high ? HAL_EDGE_RISING : HAL_EDGE_FALLING, now);
        } else {
            push(g, q, (rise & b) ? HAL_EDGE_RISING : HAL_EDGE_FALLING, now);
        }
    }
}

int mcu_gpio_exti_irqn(mcu_exti_kind kind, uint32_t pin)
{
    if (pin > 15u) {
        return -1;
    }
    if (kind == MCU_EXTI_G0) {
        return pin < 2u ? 5 : (pin < 4u ? 6 : 7); /* RM0444 table "Vector table" */
    }
    if (pin < 5u) {
        return 6 + (int)pin; /* RM0440 table "STM32G4 vector table": EXTI0..EXTI4 */
    }
    return pin < 10u ? 23 : 40; /* EXTI9_5, EXTI15_10 */
}

uint32_t mcu_gpio_overruns(const mcu_gpio *g)
{
    return g != NULL ? g->overruns : 0u;
}
