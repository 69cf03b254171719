/* SPDX-License-Identifier: MIT */
/**
 * @file test_mcu_fdcan_drv.c
 * @brief The FDCAN hal_can backend (mcu_fdcan) against a simulated FDCAN: INIT/CCE handshake,
 * protected registers, TX FIFO consumption, RX FIFO 0 fill from injected frames, acceptance
 * filtering from the installed elements, bus-off and recovery after 129 x 11 bits.
 *
 * The simulation decodes and encodes message RAM elements and filter elements from the layouts
 * of RM0440 chapter 44 written out here, not with the driver's code.
 */
#include <stdint.h>
#include <string.h>

#include "mcu_sim_clock.h"
#include "testlib.h"

#include "hal/hal_can.h"
#include "hal/hal_clock.h"
#include "mcu_fdcan.h"

#define NREGS 65u  /* 0x104 bytes */
#define NMRAM 212u /* 0x350 bytes */
/* Register word indices (RM0440 44.4 register map). */
#define R_DBTP  (0x00Cu / 4u)
#define R_CCCR  (0x018u / 4u)
#define R_NBTP  (0x01Cu / 4u)
#define R_ECR   (0x040u / 4u)
#define R_PSR   (0x044u / 4u)
#define R_TDCR  (0x048u / 4u)
#define R_IR    (0x050u / 4u)
#define R_IE    (0x054u / 4u)
#define R_ILS   (0x058u / 4u)
#define R_ILE   (0x05Cu / 4u)
#define R_RXGFC (0x080u / 4u)
#define R_XIDAM (0x084u / 4u)
#define R_RXF0S (0x090u / 4u)
#define R_RXF0A (0x094u / 4u)
#define R_TXBC  (0x0C0u / 4u)
#define R_TXFQS (0x0C4u / 4u)
#define R_TXBRP (0x0C8u / 4u)
#define R_TXBAR (0x0CCu / 4u)
#define R_TXBTO (0x0D4u / 4u)
#define INIT    1u
#define CCE     2u
/* Message RAM word offsets (RM0440 44.3): filters 0x000/0x070, RX FIFO 0 0x0B0, TX 0x278. */
#define M_FLE  (0x070u / 4u)
#define M_RXF0 (0x0B0u / 4u)
#define M_TXB  (0x278u / 4u)
#define ELEM   18u

typedef struct {
    uint32_t regs[NREGS];
    uint32_t cccr; /* CCCR as the controller holds it (a direct store is replaced) */
    uint32_t mram[NMRAM];
    uint32_t kernel_hz;
    uint32_t init_delay_us; /* INIT follows a write after this long */
    int init_dead;          /* INIT never follows a write (kernel clock off) */
    int init_sticky;        /* INIT never clears */
    int init_pending;
    uint32_t init_target;
    uint64_t init_at;
    int bus_off;
    int bus_dominant; /* no recessive bits: recovery never completes */
    uint64_t recovery_start;
    uint32_t tx_us; /* bus time of one frame; 0: nothing is ever sent (no ACK) */
    uint64_t tx_next;
    uint32_t txq[3];
    uint32_t txn;
    uint32_t tx_put;
    hal_can_frame sent[64];
    int n_sent;
    uint32_t rx_get;
    uint32_t rx_fill;
    int violations; /* protected writes outside configuration mode, bad acknowledges */
    mcu_sim_clock clock;
} sim;

static sim S;

static const uint8_t dlc_len[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

/* Element words -> frame, per the RM0440 element layout (independent of fdcan_msg). */
static void elem_decode(const uint32_t *e, hal_can_frame *f, int rx)
{
    memset(f, 0, sizeof *f);
    int xtd = (int)((e[0] >> 30) & 1u);
    int fdf = (int)((e[1] >> 21) & 1u);
    f->id = xtd ? (e[0] & 0x1FFFFFFFu) : ((e[0] >> 18) & 0x7FFu);
    f->flags = (uint8_t)((xtd ? HAL_CAN_FLAG_EXT : 0u) | (fdf ? HAL_CAN_FLAG_FD : 0u));
    if (fdf && ((e[1] >> 20) & 1u)) {
        f->flags |= HAL_CAN_FLAG_BRS;
    }
    if (!fdf && ((e[0] >> 29) & 1u)) {
        f->flags |= HAL_CAN_FLAG_RTR;
    }
    if (rx && fdf && ((e[0] >> 31) & 1u)) {
        f->flags |= HAL_CAN_FLAG_ESI;
    }
    uint32_t dlc = (e[1] >> 16) & 0xFu;
    f->len = fdf ? dlc_len[dlc] : (uint8_t)(dlc > 8u ? 8u : dlc);
    for (uint32_t i = 0; i < f->len; i++) {
        f->data[i] = (uint8_t)(e[2u + i / 4u] >> (8u * (i % 4u)));
    }
}

static void elem_encode(const hal_can_frame *f, uint32_t *e)
{
    int ext = (f->flags & HAL_CAN_FLAG_EXT) != 0u;
    int fd = (f->flags & HAL_CAN_FLAG_FD) != 0u;
    uint32_t dlc = 0;
    while (dlc_len[dlc] != f->len) {
        dlc++;
    }
    memset(e, 0, ELEM * 4u);
    e[0] = ext ? ((1u << 30) | f->id) : (f->id << 18);
    if ((f->flags & HAL_CAN_FLAG_RTR) != 0u) {
        e[0] |= 1u << 29;
    }
    if ((f->flags & HAL_CAN_FLAG_ESI) != 0u) {
        e[0] |= 1u << 31;
    }
    e[1] = (dlc << 16) | (fd ? 1u << 21 : 0u) | ((f->flags & HAL_CAN_FLAG_BRS) ? 1u << 20 : 0u);
    for (uint32_t i = 0; i < f->len; i++) {
        e[2u + i / 4u] |= (uint32_t)f->data[i] << (8u * (i % 4u));
    }
}

/* Nominal bit time from NBTP and the kernel clock, nanoseconds (RM0440 NBTP: fields - 1). */
static uint64_t bit_ns(void)
{
    uint32_t n = S.regs[R_NBTP];
    uint64_t brp = ((n >> 16) & 0x1FFu) + 1u;
    uint64_t ntq = 1u + ((n >> 8) & 0xFFu) + 1u + (n & 0x7Fu) + 1u;
    return brp * ntq * 1000000000u / S.kernel_hz;
}

static void sim_refresh(void)
{
    S.regs[R_CCCR] = S.cccr;
    uint32_t freel = 3u - S.txn;
    uint32_t gi = S.txn > 0 ? S.txq[0] : S.tx_put;
    S.regs[R_TXFQS] = freel | (gi << 8) | (S.tx_put << 16) | (freel == 0 ? 1u << 21 : 0u);
    S.regs[R_RXF0S] = S.rx_fill | (S.rx_get << 8) | (((S.rx_get + S.rx_fill) % 3u) << 16) |
                      (S.rx_fill == 3u ? 1u << 24 : 0u) | ((S.regs[R_IR] & 4u) ? 1u << 25 : 0u);
    S.regs[R_PSR] = (S.regs[R_PSR] & ~0x80u) | (S.bus_off ? 0x80u : 0u);
}

/* Progress with time: INIT handshake, transmissions, bus-off recovery. */
static void sim_update(void)
{
    if (S.init_pending && S.clock.now >= S.init_at) {
        S.init_pending = 0;
        if (S.init_target) {
            S.cccr |= INIT;
        } else {
            S.cccr &= ~(INIT | CCE);
            if (S.bus_off) {
                S.recovery_start = S.clock.now;
            }
        }
    }
    int running = (S.cccr & INIT) == 0u && !S.bus_off;
    while (running && S.tx_us > 0 && S.txn > 0 && S.clock.now >= S.tx_next) {
        uint32_t b = S.txq[0];
        if (S.n_sent < 64) {
            elem_decode(&S.mram[M_TXB + b * ELEM], &S.sent[S.n_sent++], 0);
        }
        S.regs[R_TXBRP] &= ~(1u << b);
        S.regs[R_TXBTO] |= 1u << b;
        S.regs[R_IR] |= 1u << 7; /* TC */
        S.txq[0] = S.txq[1];
        S.txq[1] = S.txq[2];
        S.txn--;
        S.tx_next += S.tx_us;
    }
    if (S.bus_off && (S.cccr & INIT) == 0u && !S.bus_dominant &&
        (S.clock.now - S.recovery_start) * 1000u >= 129u * 11u * bit_ns()) {
        S.bus_off = 0;
        S.regs[R_ECR] = 0;
        S.regs[R_IR] |= 1u << 19;
    }
    sim_refresh();
}

static int config_mode(void)
{
    return (S.cccr & (INIT | CCE)) == (INIT | CCE);
}

static void hook_read(void *ctx, volatile uint32_t *reg)
{
    (void)ctx;
    (void)reg;
    sim_update();
}

static void hook_write(void *ctx, volatile uint32_t *reg, uint32_t v)
{
    (void)ctx;
    uint32_t w = (uint32_t)(reg - S.regs);
    sim_update();
    switch (w) {
    case R_CCCR: {
        uint32_t cur = S.cccr;
        if ((v & INIT) != (cur & INIT) && !S.init_dead && !(S.init_sticky && !(v & INIT))) {
            S.init_pending = 1;
            S.init_target = v & INIT;
            S.init_at = S.clock.now + S.init_delay_us;
        }
        uint32_t nv = (cur & INIT) | (v & ~(INIT | CCE));
        if ((cur & INIT) && (v & CCE)) {
            nv |= CCE; /* CCE can be set only while INIT reads 1 */
        }
        if (!config_mode() && ((nv ^ cur) & ~(INIT | CCE)) != 0u) {
            S.violations++; /* FDOE/BRSE/... are protected */
            nv = (nv & (INIT | CCE)) | (cur & ~(INIT | CCE));
        }
        S.cccr = nv;
        break;
    }
    case R_NBTP:
    case R_DBTP:
    case R_TDCR:
    case R_TXBC:
    case R_RXGFC:
    case R_XIDAM:
        if (!config_mode()) {
            S.violations++;
        }
        S.regs[w] = v;
        break;
    case R_TXBAR:
        for (uint32_t b = 0; b < 3u; b++) {
            if ((v >> b) & 1u) {
                if (b != S.tx_put || S.txn == 3u) {
                    S.violations++;
                    continue;
                }
                if (S.txn == 0 || S.tx_next < S.clock.now) {
                    S.tx_next = S.clock.now + S.tx_us;
                }
                S.txq[S.txn++] = b;
                S.regs[R_TXBRP] |= 1u << b;
                S.tx_put = (S.tx_put + 1u) % 3u;
            }
        }
        S.regs[R_TXBAR] = 0;
        break;
    case R_RXF0A:
        if (S.rx_fill == 0 || v != S.rx_get) {
            S.violations++;
        } else {
            S.rx_fill--;
            S.rx_get = (S.rx_get + 1u) % 3u;
        }
        break;
    case R_IR:
        S.regs[R_IR] &= ~v;
        break;
    default:
        S.regs[w] = v;
        break;
    }
    sim_refresh();
}

static const mcu_io_hook hook = {hook_read, hook_write, NULL};

static const hal_clock clk = {&mcu_sim_clock_ops, &S.clock};

/* Acceptance filtering as the hardware does it from the installed elements and RXGFC
 * (RM0440 44.3.8 standard element, extended element, RXGFC ANFS/ANFE/RRFS/RRFE):
 * 1 stored in FIFO 0, 0 not. */
static int sim_accepts(const hal_can_frame *f)
{
    uint32_t gfc = S.regs[R_RXGFC];
    int ext = (f->flags & HAL_CAN_FLAG_EXT) != 0u;
    if ((f->flags & HAL_CAN_FLAG_RTR) != 0u && ((gfc >> (ext ? 0 : 1)) & 1u)) {
        return 0;
    }
    if (!ext) {
        uint32_t lss = (gfc >> 16) & 0x1Fu;
        for (uint32_t i = 0; i < lss && i < 28u; i++) {
            uint32_t w = S.mram[i];
            uint32_t sft = w >> 30, sfec = (w >> 27) & 7u;
            uint32_t id1 = (w >> 16) & 0x7FFu, id2 = w & 0x7FFu;
            int m = sft == 0   ? (f->id >= id1 && f->id <= id2)
                    : sft == 1 ? (f->id == id1 || f->id == id2)
                    : sft == 2 ? ((f->id & id2) == (id1 & id2))
                               : 0;
            if (m && sfec != 0u) {
                return sfec == 1u || sfec == 5u;
            }
        }
        return ((gfc >> 4) & 3u) == 0u;
    }
    uint32_t id = f->id & S.regs[R_XIDAM];
    uint32_t lse = (gfc >> 24) & 0xFu;
    for (uint32_t i = 0; i < lse && i < 8u; i++) {
        uint32_t f0 = S.mram[M_FLE + 2u * i], f1 = S.mram[M_FLE + 2u * i + 1u];
        uint32_t efec = f0 >> 29, eft = f1 >> 30;
        uint32_t id1 = f0 & 0x1FFFFFFFu, id2 = f1 & 0x1FFFFFFFu;
        int m = (eft == 0 || eft == 3) ? (id >= id1 && id <= id2)
                : eft == 1             ? (id == id1 || id == id2)
                                       : ((id & id2) == (id1 & id2));
        if (m && efec != 0u) {
            return efec == 1u || efec == 5u;
        }
    }
    return ((gfc >> 2) & 3u) == 0u;
}

/* A frame arrives from the bus: 1 stored, 0 rejected by the filters, -1 lost (FIFO full). */
static int sim_inject(const hal_can_frame *f)
{
    if (!sim_accepts(f)) {
        return 0;
    }
    if (S.rx_fill == 3u) {
        S.regs[R_IR] |= 1u << 2; /* RF0L */
        sim_refresh();
        return -1;
    }
    elem_encode(f, &S.mram[M_RXF0 + ((S.rx_get + S.rx_fill) % 3u) * ELEM]);
    S.rx_fill++;
    S.regs[R_IR] |= 1u; /* RF0N */
    sim_refresh();
    return 1;
}

static void sim_bus_off(void)
{
    S.bus_off = 1;
    S.cccr |= INIT;
    S.regs[R_ECR] = 0xF8u;
    S.regs[R_IR] |= 1u << 19;
    sim_refresh();
}

static void sim_reset(void)
{
    memset(&S, 0, sizeof S);
    S.clock.after_wait = sim_update;
    for (uint32_t i = 0; i < NMRAM; i++) {
        S.mram[i] = 0xDEADBEEFu; /* message RAM is undefined after reset */
    }
    S.cccr = INIT; /* reset value: INIT set (RM0440 FDCAN_CCCR reset 0x0000 0001) */
    S.regs[R_XIDAM] = 0x1FFFFFFFu;
    S.clock.now = 1000;
    S.kernel_hz = 160000000u;
    S.init_delay_us = 3;
    S.tx_us = 100;
    sim_refresh();
}

static mcu_fdcan drv;
static hal_can can;

static mcu_fdcan_config cfg_classic(void)
{
    mcu_fdcan_config c = {160000000u, 500000u, 0u, 0u, 1000u, 0u};
    return c;
}

static hal_status open_with(const mcu_fdcan_config *c)
{
    S.kernel_hz = c->kernel_hz;
    return mcu_fdcan_init(&drv, S.regs, S.mram, &clk, &hook, c, &can);
}

static hal_can_frame mkframe(uint32_t id, uint8_t flags, uint8_t len, uint32_t seed)
{
    hal_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.flags = flags;
    f.len = len;
    for (uint32_t i = 0; i < len; i++) {
        f.data[i] = (uint8_t)(seed * 31u + i * 7u + 1u);
    }
    return f;
}

static int same_frame(const hal_can_frame *a, const hal_can_frame *b)
{
    return a->id == b->id && a->flags == b->flags && a->len == b->len &&
           memcmp(a->data, b->data, a->len) == 0;
}

static uint32_t rng = 12345u;
static uint32_t rnd(void)
{
    rng = rng * 1664525u + 1013904223u;
    return rng >> 8;
}

static void test_init_classic(void)
{
    sim_reset();
    S.cccr = 0; /* running from an earlier start: INIT must be requested */
    mcu_fdcan_config c = cfg_classic();
    CHECK(open_with(&c) == HAL_OK, "init");
    CHECK(S.violations == 0, "%d protected writes outside configuration mode", S.violations);
    CHECK((S.cccr & (INIT | CCE)) == 0u, "INIT/CCE left set: 0x%X", S.cccr);
    CHECK((S.cccr & (0x3u << 8)) == 0u, "FDOE/BRSE set on a classic controller");
    CHECK((S.cccr & 0xE4u) == 0u, "ASM/MON/DAR/TEST set: 0x%X", S.cccr);
    /* 500 kbit/s from 160 MHz: 2000 ns per bit exactly, sample point 87.5 % (RM0440 NBTP). */
    CHECK(bit_ns() == 2000u, "bit time %llu ns", (unsigned long long)bit_ns());
    uint32_t n = S.regs[R_NBTP];
    uint32_t seg1 = ((n >> 8) & 0xFFu) + 1u, seg2 = (n & 0x7Fu) + 1u;
    CHECK((1u + seg1) * 1000u / (1u + seg1 + seg2) == 875u, "sample point");
    CHECK((S.regs[R_TXBC] & (1u << 24)) == 0u, "TX in queue mode, not FIFO");
    CHECK(S.regs[R_RXGFC] == 0u, "RXGFC 0x%X: everything to FIFO 0 expected", S.regs[R_RXGFC]);
    CHECK(S.regs[R_XIDAM] == 0x1FFFFFFFu, "XIDAM");
    int dirty = 0;
    for (uint32_t i = 0; i < NMRAM; i++) {
        dirty += S.mram[i] != 0u;
    }
    CHECK(dirty == 0, "%d message RAM words not cleared", dirty);
    CHECK(S.regs[R_IE] == 0u && S.regs[R_ILE] == 0u, "interrupts enabled without request");
    CHECK(can.ops != NULL && can.ctx == &drv, "hal_can instance");
}

static void test_init_fd(void)
{
    sim_reset();
    mcu_fdcan_config c = {80000000u, 1000000u, 5000000u, 1u, 1000u, 0u};
    CHECK(open_with(&c) == HAL_OK, "init FD");
    CHECK(S.violations == 0, "violations %d", S.violations);
    CHECK((S.cccr & (0x3u << 8)) == (0x3u << 8), "FDOE and BRSE: 0x%X", S.cccr);
    uint32_t d = S.regs[R_DBTP];
    uint32_t brp = ((d >> 16) & 0x1Fu) + 1u, s1 = ((d >> 8) & 0x1Fu) + 1u,
             s2 = ((d >> 4) & 0xFu) + 1u;
    CHECK(80000000u / (brp * (1u + s1 + s2)) == 5000000u &&
              80000000u % (brp * (1u + s1 + s2)) == 0u,
          "data rate from DBTP %u/%u/%u", brp, s1, s2);
    CHECK((d & 0xFu) + 1u == s2, "DSJW = DTSEG2");
    CHECK((d >> 23) & 1u, "TDC off at 5 Mbit/s");
    CHECK(((S.regs[R_TDCR] >> 8) & 0x7Fu) == brp * (1u + s1), "TDCO %u",
          (S.regs[R_TDCR] >> 8) & 0x7Fu);
    CHECK(bit_ns() == 1000u, "nominal 1 Mbit/s");
    /* FD without BRS: FDOE only, DBTP untouched. */
    sim_reset();
    mcu_fdcan_config c2 = {80000000u, 500000u, 0u, 1u, 1000u, 0u};
    CHECK(open_with(&c2) == HAL_OK, "init FD no BRS");
    CHECK((S.cccr & (0x3u << 8)) == (1u << 8), "FDOE only: 0x%X", S.cccr);
    CHECK(S.regs[R_DBTP] == 0u, "DBTP written without BRS");
}

static void test_init_errors(void)
{
    mcu_fdcan_config c = cfg_classic();
    sim_reset();
    CHECK(mcu_fdcan_init(NULL, S.regs, S.mram, &clk, &hook, &c, &can) == HAL_ERR_ARG, "NULL c");
    CHECK(mcu_fdcan_init(&drv, NULL, S.mram, &clk, &hook, &c, &can) == HAL_ERR_ARG, "NULL regs");
    CHECK(mcu_fdcan_init(&drv, S.regs, NULL, &clk, &hook, &c, &can) == HAL_ERR_ARG, "NULL mram");
    CHECK(mcu_fdcan_init(&drv, S.regs, S.mram, NULL, &hook, &c, &can) == HAL_ERR_ARG, "NULL clk");
    CHECK(mcu_fdcan_init(&drv, S.regs, S.mram, &clk, &hook, NULL, &can) == HAL_ERR_ARG, "NULL cfg");
    CHECK(mcu_fdcan_init(&drv, S.regs, S.mram, &clk, &hook, &c, NULL) == HAL_ERR_ARG, "NULL out");
    mcu_fdcan_config b = c;
    b.data_bitrate = 2000000u; /* BRS without FD */
    CHECK(open_with(&b) == HAL_ERR_ARG, "data rate without FD");
    b.fd = 1;
    b.data_bitrate = 250000u; /* below the nominal rate */
    CHECK(open_with(&b) == HAL_ERR_ARG, "data rate below nominal");
    b.data_bitrate = 3000000u; /* 160 MHz / 3 Mbit/s is not whole */
    CHECK(open_with(&b) == HAL_ERR_UNSUPPORTED, "data rate without exact timing");
    b = c;
    b.kernel_hz = 170000000u;
    b.bitrate = 800000u; /* docs/mcu.md: impossible at 170 MHz */
    CHECK(open_with(&b) == HAL_ERR_UNSUPPORTED, "800k at 170 MHz");
    b = c;
    b.bitrate = 50000u;
    CHECK(open_with(&b) == HAL_ERR_ARG, "rate out of range");
    CHECK(S.violations == 0 && S.regs[R_NBTP] == 0u, "failed checks touched registers");
    /* Kernel clock off: INIT never follows. */
    sim_reset();
    S.cccr = 0;
    S.init_dead = 1;
    uint64_t t0 = S.clock.now;
    CHECK(open_with(&c) == HAL_ERR_NO_DEVICE, "dead controller");
    CHECK(S.clock.now - t0 >= 1000u, "gave up after %llu us, before the timeout",
          (unsigned long long)(S.clock.now - t0));
    /* INIT never released. */
    sim_reset();
    S.init_sticky = 1;
    CHECK(open_with(&c) == HAL_ERR_IO, "INIT stuck");
    /* Clock failing at each call in turn, and a clock that does not advance. */
    for (long k = 1; k <= 3; k++) {
        sim_reset();
        S.cccr = 0;
        S.clock.fail_at = k;
        hal_status st = open_with(&c);
        CHECK(st == HAL_ERR_IO, "clock failing at call %ld: %d", k, st);
    }
    sim_reset();
    S.cccr = 0;
    S.clock.frozen = 1;
    CHECK(open_with(&c) == HAL_ERR_IO, "frozen clock");
}

/* Independent reference: best data-phase sample-point error over every DBTP setting. */
static long double best_data_sp(uint32_t f, uint32_t rate)
{
    long double best = -1.0L;
    for (uint32_t brp = 1; brp <= 32u; brp++) {
        for (uint32_t s1 = 1; s1 <= 32u; s1++) {
            for (uint32_t s2 = 1; s2 <= 16u; s2++) {
                uint64_t ntq = 1u + s1 + s2;
                if (ntq < 5u || (uint64_t)rate * brp * ntq != f) {
                    continue;
                }
                long double e = (long double)(1u + s1) / (long double)ntq - 0.75L;
                e = e < 0 ? -e : e;
                if (best < 0 || e < best) {
                    best = e;
                }
            }
        }
    }
    return best;
}

static void test_data_timing(void)
{
    static const uint32_t clocks[] = {170000000u, 160000000u, 80000000u, 64000000u,
                                      48000000u,  40000000u,  16000000u, 8000000u};
    static const uint32_t rates[] = {1000000u, 2000000u, 4000000u, 5000000u, 8000000u};
    int checked = 0;
    for (size_t i = 0; i < TEST_COUNT(clocks); i++) {
        for (size_t j = 0; j < TEST_COUNT(rates); j++) {
            mcu_fdcan_dtiming t;
            hal_status st = mcu_fdcan_dtiming_calc(clocks[i], rates[j], &t);
            long double ref = best_data_sp(clocks[i], rates[j]);
            if (ref < 0 || ref > 0.050L + 1e-12L) {
                CHECK(st == HAL_ERR_UNSUPPORTED, "%u/%u: %d", clocks[i], rates[j], st);
                continue;
            }
            CHECK(st == HAL_OK, "%u/%u: %d", clocks[i], rates[j], st);
            if (st != HAL_OK) {
                continue;
            }
            uint64_t ntq = 1u + t.seg1 + t.seg2;
            CHECK((uint64_t)rates[j] * t.prescaler * ntq == clocks[i], "rate not exact");
            long double e = (long double)(1u + t.seg1) / (long double)ntq - 0.75L;
            e = e < 0 ? -e : e;
            CHECK(e <= ref + 1e-12L, "%u/%u: sample point error %Lf, best %Lf", clocks[i], rates[j],
                  e, ref);
            CHECK(t.sjw == t.seg2 && t.seg2 <= 16u && t.seg1 <= 32u && t.prescaler <= 32u,
                  "fields");
            checked++;
        }
    }
    CHECK(checked >= 28, "only %d settings", checked);
    test_figure("data timings checked against the exhaustive search", "%d", checked);
    mcu_fdcan_dtiming t;
    CHECK(mcu_fdcan_dtiming_calc(80000000u, 5000000u, NULL) == HAL_ERR_ARG, "NULL");
    CHECK(mcu_fdcan_dtiming_calc(80000000u, 9000000u, &t) == HAL_ERR_ARG, "above 8M");
    CHECK(mcu_fdcan_dtiming_calc(80000000u, 100000u, &t) == HAL_ERR_ARG, "below 125k");
    CHECK(mcu_fdcan_dtiming_calc(7000000u, 2000000u, &t) == HAL_ERR_UNSUPPORTED, "3.5 tq");
}

/* Frame flags of the round-trip kinds: 0 classic, 1 classic RTR, 2 FD, 3 FD BRS, 4 FD BRS ESI;
 * ext: extended identifier. */
static uint8_t kind_flags(int kind, int ext)
{
    return (uint8_t)((ext ? HAL_CAN_FLAG_EXT : 0u) | (kind == 1 ? HAL_CAN_FLAG_RTR : 0u) |
                     (kind >= 2 ? HAL_CAN_FLAG_FD : 0u) | (kind >= 3 ? HAL_CAN_FLAG_BRS : 0u) |
                     (kind == 4 ? HAL_CAN_FLAG_ESI : 0u));
}

static void test_tx_round_trip(void)
{
    sim_reset();
    mcu_fdcan_config c = {80000000u, 1000000u, 4000000u, 1u, 1000u, 0u};
    CHECK(open_with(&c) == HAL_OK, "init");
    static const uint32_t std_ids[] = {0u, 1u, 0x123u, 0x555u, 0x7FFu};
    static const uint32_t ext_ids[] = {0u, 0x800u, 0x12345678u, 0x1FFFFFFFu};
    int n = 0;
    int bad = 0;
    for (int kind = 0; kind < 4; kind++) { /* classic, classic RTR, FD, FD BRS */
        for (int ext = 0; ext < 2; ext++) {
            for (uint32_t d = 0; d < 16u; d++) {
                if (kind < 2 && d > 8u) {
                    continue;
                }
                uint8_t fl = kind_flags(kind, ext);
                uint32_t id = ext ? ext_ids[d % 4u] : std_ids[d % 5u];
                hal_can_frame f = mkframe(id, fl, dlc_len[d], (uint32_t)n);
                S.n_sent = 0;
                hal_status st = hal_can_send(&can, &f, 10000u);
                CHECK(st == HAL_OK, "send kind %d ext %d dlc %u: %d", kind, ext, d, st);
                (void)mcu_sim_clock_wait(&S.clock, S.clock.now + 200u); /* the bus takes it */
                if (S.n_sent != 1 || !same_frame(&S.sent[0], &f)) {
                    bad++;
                }
                n++;
            }
        }
    }
    CHECK(bad == 0, "%d of %d frames differ on the bus", bad, n);
    CHECK(S.violations == 0, "violations %d", S.violations);
    test_figure("TX round trips (std/ext, classic/RTR/FD/BRS, every DLC)", "%d", n);
}

static void test_rx_round_trip(void)
{
    sim_reset();
    mcu_fdcan_config c = {80000000u, 1000000u, 4000000u, 1u, 1000u, 0u};
    CHECK(open_with(&c) == HAL_OK, "init");
    int n = 0;
    int bad = 0;
    for (int kind = 0; kind < 5; kind++) { /* classic, RTR, FD, FD BRS, FD BRS ESI */
        for (int ext = 0; ext < 2; ext++) {
            for (uint32_t d = 0; d < 16u; d++) {
                if (kind < 2 && d > 8u) {
                    continue;
                }
                uint8_t fl = kind_flags(kind, ext);
                hal_can_frame f =
                    mkframe(ext ? 0x1ABCDEFu + d : 0x700u + d, fl, dlc_len[d], (uint32_t)n);
                CHECK(sim_inject(&f) == 1, "inject");
                hal_can_frame g;
                memset(&g, 0xAA, sizeof g);
                hal_status st = hal_can_receive(&can, &g, 0u);
                if (st != HAL_OK || !same_frame(&f, &g) || g.timestamp_us != S.clock.now) {
                    bad++;
                }
                n++;
            }
        }
    }
    CHECK(bad == 0, "%d of %d frames differ after RX FIFO 0", bad, n);
    CHECK(S.violations == 0, "violations (acknowledge) %d", S.violations);
    /* FIFO order over the wrap of the get index. */
    for (uint32_t i = 0; i < 3u; i++) {
        hal_can_frame f = mkframe(0x10u + i, 0, 1, i);
        CHECK(sim_inject(&f) == 1, "inject %u", i);
    }
    for (uint32_t i = 0; i < 3u; i++) {
        hal_can_frame g;
        CHECK(hal_can_receive(&can, &g, 0u) == HAL_OK && g.id == 0x10u + i, "order %u", i);
    }
    test_figure("RX round trips (std/ext, classic/RTR/FD/BRS/ESI, every DLC)", "%d", n);
}

static void test_tx_full(void)
{
    sim_reset();
    mcu_fdcan_config c = cfg_classic();
    CHECK(open_with(&c) == HAL_OK, "init");
    S.tx_us = 0; /* nobody acknowledges: frames stay pending */
    hal_can_frame f = mkframe(0x100u, 0, 8, 1);
    for (int i = 0; i < 3; i++) {
        CHECK(hal_can_send(&can, &f, 0u) == HAL_OK, "send %d into a free element", i);
    }
    uint64_t t0 = S.clock.now;
    CHECK(hal_can_send(&can, &f, 500u) == HAL_ERR_FULL, "fourth send");
    CHECK(S.clock.now - t0 >= 500u, "FULL before the timeout (%llu us)",
          (unsigned long long)(S.clock.now - t0));
    CHECK(hal_can_send(&can, &f, 0u) == HAL_ERR_FULL, "timeout 0");
    /* The bus starts taking frames: a waiting send gets the element freed. */
    S.tx_us = 100;
    S.tx_next = S.clock.now + 100u;
    S.n_sent = 0;
    CHECK(hal_can_send(&can, &f, 1000u) == HAL_OK, "send waits for a free element");
    (void)mcu_sim_clock_wait(&S.clock, S.clock.now + 1000u);
    CHECK(S.n_sent == 4, "sent %d, expected 4 in order", S.n_sent);
    CHECK(S.violations == 0, "violations %d", S.violations);
}

static void test_send_errors(void)
{
    sim_reset();
    mcu_fdcan_config c = cfg_classic();
    CHECK(open_with(&c) == HAL_OK, "init");
    hal_can_frame fd = mkframe(0x100u, HAL_CAN_FLAG_FD, 12, 1);
    CHECK(hal_can_send(&can, &fd, 0u) == HAL_ERR_UNSUPPORTED, "FD on a classic controller");
    hal_can_frame bad = mkframe(0x800u, 0, 1, 1);
    CHECK(hal_can_send(&can, &bad, 0u) == HAL_ERR_ARG, "11-bit ID out of range");
    sim_reset();
    mcu_fdcan_config c2 = {80000000u, 500000u, 0u, 1u, 1000u, 0u};
    CHECK(open_with(&c2) == HAL_OK, "init FD");
    CHECK(hal_can_send(&can, &fd, 0u) == HAL_OK, "FD frame");
    hal_can_frame brs = mkframe(0x100u, HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS, 12, 1);
    CHECK(hal_can_send(&can, &brs, 0u) == HAL_ERR_UNSUPPORTED, "BRS without a data rate");
    sim_bus_off();
    CHECK(hal_can_send(&can, &fd, 1000u) == HAL_ERR_BUS_OFF, "bus-off");
    sim_reset();
    CHECK(open_with(&c2) == HAL_OK, "init");
    mcu_sim_clock_fail_after(&S.clock, 0);
    CHECK(hal_can_send(&can, &fd, 100u) == HAL_ERR_IO, "clock failure");
}

static void test_rx_timeout_overflow(void)
{
    sim_reset();
    mcu_fdcan_config c = cfg_classic();
    CHECK(open_with(&c) == HAL_OK, "init");
    hal_can_frame g;
    uint64_t t0 = S.clock.now;
    CHECK(hal_can_receive(&can, &g, 700u) == HAL_ERR_TIMEOUT, "empty FIFO");
    CHECK(S.clock.now - t0 >= 700u, "timeout early");
    CHECK(hal_can_receive(&can, &g, 0u) == HAL_ERR_TIMEOUT, "timeout 0");
    for (uint32_t i = 0; i < 4u; i++) {
        hal_can_frame f = mkframe(0x200u + i, 0, 2, i);
        CHECK(sim_inject(&f) == (i < 3u ? 1 : -1), "inject %u", i);
    }
    for (uint32_t i = 0; i < 3u; i++) {
        CHECK(hal_can_receive(&can, &g, 0u) == HAL_OK && g.id == 0x200u + i, "frame %u", i);
    }
    CHECK(drv.rx_lost == 1u, "lost count %u", drv.rx_lost);
    CHECK((S.regs[R_IR] & 4u) == 0u, "RF0L not cleared");
    CHECK(hal_can_receive(&can, &g, 0u) == HAL_ERR_TIMEOUT, "drained");
    sim_bus_off();
    CHECK(hal_can_receive(&can, &g, 1000u) == HAL_ERR_BUS_OFF, "bus-off");
    /* A get index outside the 3 elements (corrupt status) is an I/O error, not a frame. */
    sim_reset();
    CHECK(open_with(&c) == HAL_OK, "init");
    hal_can_frame f = mkframe(0x1u, 0, 0, 0);
    CHECK(sim_inject(&f) == 1, "inject");
    S.rx_get = 3;
    CHECK(hal_can_receive(&can, &g, 0u) == HAL_ERR_IO, "bad get index");
    sim_reset();
    CHECK(open_with(&c) == HAL_OK, "init");
    CHECK(sim_inject(&f) == 1, "inject");
    mcu_sim_clock_fail_after(&S.clock, 1); /* the timestamp read fails */
    CHECK(hal_can_receive(&can, &g, 0u) == HAL_ERR_IO, "timestamp clock failure");
}

static hal_can_frame random_frame(void)
{
    uint32_t r = rnd();
    int ext = (r & 1u) != 0u;
    /* IDs clustered so that masks hit often. */
    uint32_t id = ext ? ((rnd() & 3u) == 0 ? rnd() & 0x1FFFFFFFu : 0x18DA0000u | (rnd() & 0xFFFFu))
                      : ((rnd() & 3u) == 0 ? rnd() & 0x7FFu : 0x100u | (rnd() & 0xFFu));
    uint8_t fl =
        (uint8_t)((ext ? HAL_CAN_FLAG_EXT : 0u) | ((r & 6u) == 6u ? HAL_CAN_FLAG_RTR : 0u));
    return mkframe(id, fl, (uint8_t)(fl & HAL_CAN_FLAG_RTR ? 0u : (r >> 4) % 9u), r);
}

static hal_can_filter random_filter(void)
{
    hal_can_filter f;
    static const uint32_t masks[] = {0x7FFu,      0x7F0u,      0x700u,      0u,
                                     0x1FFFFFFFu, 0x1FFF0000u, 0xFFFFFFFFu, 0x1FFFFF00u};
    f.fmt = (hal_can_filter_fmt)(rnd() % 3u);
    f.mask = masks[rnd() % 8u];
    uint32_t k = rnd() % 4u;
    f.id = k == 0   ? (0x100u | (rnd() & 0xF0u))
           : k == 1 ? (0x18DA0000u | (rnd() & 0xFF00u))
           : k == 2 ? (rnd() & 0x7FFu)
                    : rnd() * 131u; /* may have bits no identifier has */
    return f;
}

static void test_filters(void)
{
    sim_reset();
    mcu_fdcan_config c = cfg_classic();
    CHECK(open_with(&c) == HAL_OK, "init");
    /* After init everything passes. */
    hal_can_frame f = mkframe(0x7FFu, 0, 1, 0), g;
    hal_can_frame fe = mkframe(0x1FFFFFFFu, HAL_CAN_FLAG_EXT, 1, 0);
    CHECK(sim_inject(&f) == 1 && sim_inject(&fe) == 1, "accept all after init");
    while (hal_can_receive(&can, &g, 0u) == HAL_OK) {
    }
    /* Reference: the hal_can contract, a frame passes when any filter matches it. */
    int sets = 0, frames = 0, wrong = 0, sw_sets = 0;
    for (int s = 0; s < 300; s++) {
        hal_can_filter fl[HAL_CAN_MAX_FILTERS];
        size_t n = s == 0 ? 0u : s < 20 ? 16u : rnd() % (HAL_CAN_MAX_FILTERS + 1u);
        for (size_t i = 0; i < n; i++) {
            fl[i] = random_filter();
            if (s < 20) {
                fl[i].fmt = HAL_CAN_FILTER_ANY; /* 16 extended-capable: software path */
            }
        }
        CHECK(hal_can_set_filters(&can, fl, n) == HAL_OK, "set %zu filters", n);
        CHECK((S.cccr & (INIT | CCE)) == 0u, "left in configuration mode");
        sw_sets += drv.sw_ext;
        for (int k = 0; k < 40; k++) {
            hal_can_frame x = random_frame();
            int want = 0;
            for (size_t i = 0; i < n; i++) {
                want |= hal_can_filter_match(&fl[i], &x);
            }
            int stored = sim_inject(&x);
            int got = 0;
            if (stored == 1) {
                got = hal_can_receive(&can, &g, 0u) == HAL_OK;
                if (got && !same_frame(&g, &x)) {
                    wrong++;
                }
            }
            if (got != want) {
                wrong++;
            }
            frames++;
        }
        sets++;
    }
    CHECK(wrong == 0, "%d of %d frames filtered against the hal_can rule", wrong, frames);
    CHECK(sw_sets >= 19, "software extended path used in %d sets", sw_sets);
    CHECK(S.violations == 0, "violations %d", S.violations);
    test_figure("filter sets x frames checked", "%d x 40 = %d", sets, frames);
    /* n = 0 receives nothing, in hardware. */
    CHECK(hal_can_set_filters(&can, NULL, 0) == HAL_OK, "no filters");
    CHECK(sim_inject(&f) == 0 && sim_inject(&fe) == 0, "rejected by the controller");
    /* Configuration mode never reached. */
    S.init_dead = 1;
    CHECK(hal_can_set_filters(&can, NULL, 0) == HAL_ERR_IO, "INIT not acknowledged");
    /* While bus-off the controller stays in INIT: set_filters must not start the recovery. */
    sim_reset();
    CHECK(open_with(&c) == HAL_OK, "init");
    sim_bus_off();
    hal_can_filter one = {0x123u, 0x7FFu, HAL_CAN_FILTER_STD};
    CHECK(hal_can_set_filters(&can, &one, 1) == HAL_OK, "filters while bus-off");
    CHECK((S.cccr & INIT) && !(S.cccr & CCE), "CCCR 0x%X: INIT kept, CCE off", S.cccr);
    CHECK(S.violations == 0, "violations %d", S.violations);
}

static void test_state(void)
{
    sim_reset();
    mcu_fdcan_config c = cfg_classic();
    CHECK(open_with(&c) == HAL_OK, "init");
    hal_can_status st = {0};
    S.regs[R_ECR] = (5u << 8) | 3u;
    CHECK(hal_can_get_state(&can, &st) == HAL_OK, "state");
    CHECK(st.state == HAL_CAN_ERROR_ACTIVE && st.tx_errors == 3u && st.rx_errors == 5u &&
              st.counters_known,
          "active %d %u %u", st.state, st.tx_errors, st.rx_errors);
    S.regs[R_PSR] = 0x40u; /* EW */
    S.regs[R_ECR] = 100u;
    CHECK(hal_can_get_state(&can, &st) == HAL_OK && st.state == HAL_CAN_ERROR_WARNING, "warning");
    S.regs[R_PSR] = 0x60u; /* EP */
    S.regs[R_ECR] = (1u << 15) | 130u;
    CHECK(hal_can_get_state(&can, &st) == HAL_OK && st.state == HAL_CAN_ERROR_PASSIVE &&
              st.rx_errors == 128u && st.tx_errors == 130u,
          "passive");
    sim_bus_off();
    CHECK(hal_can_get_state(&can, &st) == HAL_OK && st.state == HAL_CAN_BUS_OFF &&
              st.tx_errors >= 256u,
          "bus-off %d %u", st.state, st.tx_errors);
}

static void test_recover(void)
{
    static const uint32_t rates[] = {125000u, 500000u, 1000000u};
    for (size_t r = 0; r < TEST_COUNT(rates); r++) {
        sim_reset();
        mcu_fdcan_config c = {160000000u, rates[r], 0u, 0u, 1000u, 0u};
        CHECK(open_with(&c) == HAL_OK, "init");
        CHECK(hal_can_recover(&can) == HAL_OK, "not bus-off: no effect");
        CHECK((S.cccr & INIT) == 0u, "INIT set by recover");
        sim_bus_off();
        hal_can_frame f = mkframe(0x100u, 0, 1, 0);
        CHECK(hal_can_send(&can, &f, 0u) == HAL_ERR_BUS_OFF, "send while bus-off");
        uint64_t t0 = S.clock.now;
        CHECK(hal_can_recover(&can) == HAL_OK, "recover at %u", rates[r]);
        /* 129 x 11 recessive bits at the nominal rate (ISO 11898-1 bus-off recovery). */
        uint64_t need = (129u * 11u * 1000000u) / rates[r];
        CHECK(S.clock.now - t0 >= need, "recovered after %llu us, at least %llu needed",
              (unsigned long long)(S.clock.now - t0), (unsigned long long)need);
        CHECK(S.clock.now - t0 <= need + need / 4u + 1000u + 20u, "waited %llu us",
              (unsigned long long)(S.clock.now - t0));
        hal_can_status st;
        CHECK(hal_can_get_state(&can, &st) == HAL_OK && st.state == HAL_CAN_ERROR_ACTIVE,
              "active again");
        S.n_sent = 0;
        CHECK(hal_can_send(&can, &f, 0u) == HAL_OK, "send after recovery");
        (void)mcu_sim_clock_wait(&S.clock, S.clock.now + 500u);
        CHECK(S.n_sent == 1, "frame on the bus after recovery");
        test_figure("bus-off recovery time", "%u bit/s: %llu us", rates[r],
                    (unsigned long long)(S.clock.now - t0 - 500u));
    }
    /* Bus held dominant: no 129 x 11 recessive bits, still bus-off. */
    sim_reset();
    mcu_fdcan_config c = cfg_classic();
    CHECK(open_with(&c) == HAL_OK, "init");
    sim_bus_off();
    S.bus_dominant = 1;
    CHECK(hal_can_recover(&can) == HAL_ERR_BUS_OFF, "dominant bus");
    S.bus_dominant = 0;
    CHECK(hal_can_recover(&can) == HAL_OK, "retry once the bus is free");
    /* INIT cannot be cleared. */
    sim_reset();
    CHECK(open_with(&c) == HAL_OK, "init");
    sim_bus_off();
    S.init_sticky = 1;
    CHECK(hal_can_recover(&can) == HAL_ERR_IO, "INIT stuck");
    CHECK(S.violations == 0, "violations %d", S.violations);
}

static void test_irq(void)
{
    sim_reset();
    mcu_fdcan_config c = cfg_classic();
    c.irq_enable = MCU_FDCAN_IR_RF0N | MCU_FDCAN_IR_TC | MCU_FDCAN_IR_BO;
    S.regs[R_IR] = 0xFFFFu; /* stale flags from before */
    CHECK(open_with(&c) == HAL_OK, "init");
    CHECK(S.regs[R_IR] == 0u, "stale IR flags 0x%X", S.regs[R_IR]);
    CHECK(S.regs[R_IE] == c.irq_enable && S.regs[R_ILE] == 1u && S.regs[R_ILS] == 0u,
          "IE 0x%X ILE 0x%X", S.regs[R_IE], S.regs[R_ILE]);
    for (uint32_t i = 0; i < 4u; i++) {
        hal_can_frame f = mkframe(i, 0, 0, 0);
        (void)sim_inject(&f);
    }
    uint32_t ir = mcu_fdcan_irq(&drv);
    CHECK(ir == (MCU_FDCAN_IR_RF0N | MCU_FDCAN_IR_RF0L), "IR 0x%X", ir);
    CHECK(S.regs[R_IR] == 0u, "IR not cleared: 0x%X", S.regs[R_IR]);
    CHECK(drv.rx_lost == 1u && drv.irq_flags == ir, "lost %u flags 0x%X", drv.rx_lost,
          drv.irq_flags);
    CHECK(mcu_fdcan_irq(&drv) == 0u, "second call sees nothing");
    CHECK(mcu_fdcan_irq(NULL) == 0u, "NULL");
    sim_bus_off();
    CHECK(mcu_fdcan_irq(&drv) == MCU_FDCAN_IR_BO, "bus-off flag");
    CHECK(mcu_fdcan_stop(&drv) == HAL_OK && (S.cccr & INIT), "stop");
    CHECK(mcu_fdcan_stop(NULL) == HAL_ERR_ARG, "stop NULL");
}

/* Without a hook the driver works on plain memory (the chip's path): every access is a direct
 * load or store, and the written words are there to read back. */
static void test_no_hook(void)
{
    static uint32_t regs[NREGS], mram[NMRAM];
    memset(regs, 0, sizeof regs);
    regs[R_CCCR] = INIT; /* reset value */
    mcu_fdcan d;
    hal_can h;
    mcu_fdcan_config c = cfg_classic();
    CHECK(mcu_fdcan_init(&d, regs, mram, &clk, NULL, &c, &h) == HAL_OK, "init on plain memory");
    CHECK(regs[R_CCCR] == 0u && regs[R_NBTP] != 0u && regs[R_XIDAM] == 0x1FFFFFFFu, "registers");
    regs[R_TXFQS] = (1u << 16) | 2u; /* two free, put index 1 */
    hal_can_frame f = mkframe(0x321u, 0, 2, 3);
    CHECK(hal_can_send(&h, &f, 0u) == HAL_OK, "send");
    CHECK(regs[R_TXBAR] == 2u && mram[M_TXB + ELEM] == (0x321u << 18), "TXBAR 0x%X T0 0x%X",
          regs[R_TXBAR], mram[M_TXB + ELEM]);
    regs[R_TXFQS] = 1u << 21; /* full */
    CHECK(hal_can_send(&h, &f, 0u) == HAL_ERR_FULL, "full");
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_init_classic), TEST(test_init_fd),       TEST(test_init_errors),
        TEST(test_data_timing),  TEST(test_tx_round_trip), TEST(test_rx_round_trip),
        TEST(test_tx_full),      TEST(test_send_errors),   TEST(test_rx_timeout_overflow),
        TEST(test_filters),      TEST(test_state),         TEST(test_recover),
        TEST(test_irq),          TEST(test_no_hook),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
