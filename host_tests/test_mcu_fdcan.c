/* SPDX-License-Identifier: MIT */
/**
 * @file test_mcu_fdcan.c
 * @brief FDCAN bit timing, NBTP packing and standard ID filters against the reference manual
 * and an exhaustive search, on simulated register blocks.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "testlib.h"

#include "fdcan_filter.h"
#include "fdcan_regs.h"
#include "fdcan_timing.h"

/* Kernel clocks a node may run FDCAN from: G4 PLL 170/160/80 MHz, G0 64/48 MHz, HSI 16 MHz,
 * an 8 MHz crystal, and 10 MHz (1 Mbit/s only with a 90 % sample point). */
static const uint32_t clocks[] = {170000000u, 160000000u, 80000000u, 64000000u,
                                  48000000u,  16000000u,  10000000u, 8000000u};
static const uint32_t rates[] = {125000u, 250000u, 500000u, 800000u, 1000000u};

/* Independent reference: every (brp, seg1, seg2) within the NBTP fields giving the exact
 * bitrate; returns the smallest sample-point error (fraction) or -1 when none exists. */
static long double best_sp_error(uint32_t f, uint32_t rate, long double sp)
{
    long double best = -1.0L;
    for (uint32_t brp = 1; brp <= 512; brp++) {
        if (f % ((uint64_t)rate * brp) != 0u) {
            continue; /* no whole number of quanta per bit: nothing below can match */
        }
        for (uint32_t seg1 = 2; seg1 <= 256; seg1++) {
            for (uint32_t seg2 = 1; seg2 <= 128; seg2++) {
                uint64_t ntq = 1u + seg1 + seg2;
                if (ntq < 8u || (uint64_t)rate * brp * ntq != f) {
                    continue;
                }
                long double e = fabsl((long double)(1u + seg1) / (long double)ntq - sp);
                if (best < 0.0L || e < best) {
                    best = e;
                }
            }
        }
    }
    return best;
}

static void test_timing_table(void)
{
    printf("  clock MHz  kbit/s  brp seg1 seg2 sjw  tq  sample   NBTP\n");
    for (size_t c = 0; c < TEST_COUNT(clocks); c++) {
        for (size_t r = 0; r < TEST_COUNT(rates); r++) {
            uint32_t f = clocks[c];
            uint32_t b = rates[r];
            fdcan_timing t;
            memset(&t, 0, sizeof t);
            hal_status st = fdcan_timing_calc(f, b, 875, &t);
            long double ref = best_sp_error(f, b, 0.875L);
            if (ref < 0.0L || ref > 0.020L) {
                CHECK(st == HAL_ERR_UNSUPPORTED, "%u Hz %u bit/s: %d, expected unsupported", f, b,
                      st);
                printf("  %9.3f %7u  impossible (%s)\n", f / 1e6, b / 1000u,
                       ref < 0.0L ? "no exact divisor" : "sample point off by more than 2 %");
                continue;
            }
            CHECK(st == HAL_OK, "%u Hz %u bit/s: %d", f, b, st);
            if (st != HAL_OK) {
                continue;
            }
            uint32_t ntq = 1u + t.seg1 + t.seg2;
            CHECK((uint64_t)b * t.prescaler * ntq == f, "%u Hz %u bit/s: not exact", f, b);
            CHECK(t.prescaler >= 1 && t.prescaler <= 512 && t.seg1 >= 2 && t.seg1 <= 256 &&
                      t.seg2 >= 1 && t.seg2 <= 128 && t.sjw == t.seg2 && ntq >= 8,
                  "%u %u: fields %u %u %u %u", f, b, t.prescaler, t.seg1, t.seg2, t.sjw);
            long double sp = (long double)(1u + t.seg1) / ntq;
            CHECK(fabsl(sp - 0.875L) <= ref + 1e-15L, "%u %u: sample point %.4Lf not the best", f,
                  b, sp);
            CHECK(fabsl(sp - 0.875L) <= 0.020L, "%u %u: sample point %.4Lf", f, b, sp);
            CHECK(t.sample_permille == (uint16_t)floorl(sp * 1000.0L + 1e-9L), "%u %u: permille %u",
                  f, b, t.sample_permille);
            uint32_t nbtp = 0;
            CHECK(fdcan_timing_nbtp(&t, &nbtp) == HAL_OK, "nbtp");
            printf("  %9.3f %7u  %3u %4u %4u %3u %3u  %5.1f %%  0x%08X\n", f / 1e6, b / 1000u,
                   t.prescaler, t.seg1, t.seg2, t.sjw, ntq, (double)(sp * 100.0L), nbtp);
        }
    }
}

static void test_timing_known(void)
{
    fdcan_timing t;
    /* 8 MHz, 1 Mbit/s: 8 quanta, the only split at 87.5 % is 1 + 6 + 1. */
    CHECK(fdcan_timing_calc(8000000u, 1000000u, 875, &t) == HAL_OK && t.prescaler == 1 &&
              t.seg1 == 6 && t.seg2 == 1 && t.sample_permille == 875,
          "8 MHz 1M: %u %u %u", t.prescaler, t.seg1, t.seg2);
    /* 160 MHz, 500 kbit/s: brp 1 gives 320 tq, seg1 would need 279 > 256; brp 2: 160 tq. */
    CHECK(fdcan_timing_calc(160000000u, 500000u, 875, &t) == HAL_OK && t.prescaler == 2 &&
              t.seg1 == 139 && t.seg2 == 20,
          "160 MHz 500k: %u %u %u", t.prescaler, t.seg1, t.seg2);
    /* 80 % requested at 16 MHz, 500 kbit/s: 32 tq, 25.6 rounds to 26 quanta up to the sample
     * point (81.25 %, 1.25 % off; 25 quanta would be 78.1 %, 1.9 % off). */
    CHECK(fdcan_timing_calc(16000000u, 500000u, 800, &t) == HAL_OK && t.prescaler == 1 &&
              t.seg1 == 25 && t.seg2 == 6,
          "16 MHz 500k 80%%: %u %u %u", t.prescaler, t.seg1, t.seg2);
}

static void test_timing_errors(void)
{
    fdcan_timing t;
    CHECK(fdcan_timing_calc(80000000u, 124999u, 875, &t) == HAL_ERR_ARG, "below 125k");
    CHECK(fdcan_timing_calc(80000000u, 1000001u, 875, &t) == HAL_ERR_ARG, "above 1M");
    CHECK(fdcan_timing_calc(80000000u, 0u, 875, &t) == HAL_ERR_ARG, "zero rate");
    CHECK(fdcan_timing_calc(0u, 500000u, 875, &t) == HAL_ERR_ARG, "zero clock");
    CHECK(fdcan_timing_calc(80000000u, 500000u, 499, &t) == HAL_ERR_ARG, "sp 49.9 %%");
    CHECK(fdcan_timing_calc(80000000u, 500000u, 951, &t) == HAL_ERR_ARG, "sp 95.1 %%");
    CHECK(fdcan_timing_calc(80000000u, 500000u, 875, NULL) == HAL_ERR_ARG, "NULL");
    /* 7 quanta per bit at most: below the ISO 11898-1 minimum of 8. */
    CHECK(fdcan_timing_calc(7000000u, 1000000u, 875, &t) == HAL_ERR_UNSUPPORTED, "7 MHz 1M");
    /* A prime clock divides into no whole number of quanta per bit. */
    CHECK(fdcan_timing_calc(7999993u, 125000u, 875, &t) == HAL_ERR_UNSUPPORTED, "prime clock");
    /* 10 MHz at 1 Mbit/s: 10 quanta, sample point 80 % or 90 %: 2.5 % off. */
    CHECK(fdcan_timing_calc(10000000u, 1000000u, 875, &t) == HAL_ERR_UNSUPPORTED, "10 MHz 1M");
    CHECK(fdcan_timing_calc(10000000u, 1000000u, 900, &t) == HAL_OK && t.seg1 == 8 && t.seg2 == 1,
          "10 MHz 1M at 90 %%");
}

/*
 * The oscillator tolerance the images' timings give (docs/mcu.md, "CAN needs a crystal"):
 * ISO 11898-1 allows df <= SJW / (20 NBT) and df <= min(PS1, PS2) / (2 (13 NBT - PS2)) for NBT
 * quanta per bit.  FDCAN's seg1 is the propagation and phase 1 segments together; the
 * smaller of seg1 and seg2 stands for min(PS1, PS2) (seg2 in every timing here).
 */
static long double osc_tolerance(const fdcan_timing *t)
{
    const long double nbt = 1.0L + t->seg1 + t->seg2;
    const long double ps = t->seg1 < t->seg2 ? t->seg1 : t->seg2;
    const long double a = (long double)t->sjw / (20.0L * nbt);
    const long double b = ps / (2.0L * (13.0L * nbt - t->seg2));
    return a < b ? a : b;
}

static void test_timing_tolerance(void)
{
    /* the kernel clocks of the two images (170 MHz G4, 64 MHz G0, from HSI16 or a crystal) at
     * every bitrate the images accept, at the driver's 87.5 % sample point */
    static const uint32_t image_clocks[] = {170000000u, 64000000u};
    static const uint32_t image_rates[] = {125000u, 250000u, 500000u, 1000000u};
    long double worst = 1.0L;
    for (size_t c = 0; c < TEST_COUNT(image_clocks); c++) {
        for (size_t r = 0; r < TEST_COUNT(image_rates); r++) {
            fdcan_timing t;
            memset(&t, 0, sizeof t);
            CHECK(fdcan_timing_calc(image_clocks[c], image_rates[r], 875, &t) == HAL_OK,
                  "%u Hz %u bit/s", image_clocks[c], image_rates[r]);
            const long double df = osc_tolerance(&t);
            /* docs/mcu.md: 0.48 % per node (0.4797 % rounded) */
            CHECK(df >= 0.004795L, "%u Hz %u bit/s: tolerance %.4Lf %%", image_clocks[c],
                  image_rates[r], df * 100.0L);
            worst = df < worst ? df : worst;
        }
    }
    /* the figures docs/mcu.md quotes: G4 170 quanta with phase segment 2 of 21 at 500 kbit/s,
     * 21 / (2 (13 x 170 - 21)); G0 128 quanta, 16, at 500 kbit/s */
    fdcan_timing g4;
    fdcan_timing g0;
    CHECK(fdcan_timing_calc(170000000u, 500000u, 875, &g4) == HAL_OK && g4.seg1 + g4.seg2 == 169u &&
              g4.seg2 == 21u && fabsl(osc_tolerance(&g4) - 21.0L / 4378.0L) < 1e-15L,
          "G4 500k: %u %u", g4.seg1, g4.seg2);
    CHECK(fdcan_timing_calc(64000000u, 500000u, 875, &g0) == HAL_OK && g0.seg1 + g0.seg2 == 127u &&
              g0.seg2 == 16u && fabsl(osc_tolerance(&g0) - 16.0L / 3296.0L) < 1e-15L,
          "G0 500k: %u %u", g0.seg1, g0.seg2);
    test_figure("fdcan oscillator tolerance", "worst %.4Lf %% over both images' clocks, 125k..1M",
                worst * 100.0L);
}

static void test_nbtp_layout(void)
{
    /* RM0440 FDCAN_NBTP: NSJW 31:25, NBRP 24:16, NTSEG1 15:8, bit 7 reserved, NTSEG2 6:0,
     * each holding the value minus one. */
    fdcan_timing t = {2, 139, 20, 20, 0};
    uint32_t v = 0;
    CHECK(fdcan_timing_nbtp(&t, &v) == HAL_OK && v == 0x26018A13u, "0x%08X", v);
    fdcan_timing mx = {512, 256, 128, 128, 0};
    CHECK(fdcan_timing_nbtp(&mx, &v) == HAL_OK && v == 0xFFFFFF7Fu, "max 0x%08X", v);
    fdcan_timing mn = {1, 2, 1, 1, 0};
    CHECK(fdcan_timing_nbtp(&mn, &v) == HAL_OK && v == 0x00000100u, "min 0x%08X", v);
    const fdcan_timing bad[] = {{0, 10, 5, 1, 0},  {513, 10, 5, 1, 0}, {1, 1, 5, 1, 0},
                                {1, 257, 5, 1, 0}, {1, 10, 0, 1, 0},   {1, 10, 129, 1, 0},
                                {1, 10, 5, 0, 0},  {1, 10, 5, 6, 0}};
    for (size_t i = 0; i < TEST_COUNT(bad); i++) {
        v = 0x12345678u;
        CHECK(fdcan_timing_nbtp(&bad[i], &v) == HAL_ERR_ARG && v == 0x12345678u, "bad %zu", i);
    }
    CHECK(fdcan_timing_nbtp(NULL, &v) == HAL_ERR_ARG, "NULL t");
    CHECK(fdcan_timing_nbtp(&t, NULL) == HAL_ERR_ARG, "NULL out");
}

#define NREGS (FDCAN_REG_SPAN / 4u)

static void fill(uint32_t *w, size_t n, uint32_t v)
{
    for (size_t i = 0; i < n; i++) {
        w[i] = v + (uint32_t)i;
    }
}

static void test_apply_registers(void)
{
    uint32_t regs[NREGS];
    uint32_t before[NREGS];
    fdcan_timing t = {2, 139, 20, 20, 0};
    const uint32_t cccr = FDCAN_CCCR / 4u;
    const uint32_t nbtp = FDCAN_NBTP / 4u;
    CHECK(cccr == 6u && nbtp == 7u, "offsets 0x018, 0x01C");
    fill(regs, NREGS, 0xA5000000u);
    regs[cccr] = 0;
    memcpy(before, regs, sizeof regs);
    CHECK(fdcan_timing_apply(regs, &t) == HAL_ERR_STATE, "running controller");
    regs[cccr] = 1u; /* INIT only */
    CHECK(fdcan_timing_apply(regs, &t) == HAL_ERR_STATE, "INIT without CCE");
    regs[cccr] = 2u; /* CCE only */
    CHECK(fdcan_timing_apply(regs, &t) == HAL_ERR_STATE, "CCE without INIT");
    regs[cccr] = 0;
    CHECK(memcmp(regs, before, sizeof regs) == 0, "registers touched while refused");
    regs[cccr] = 3u;
    before[cccr] = 3u;
    CHECK(fdcan_timing_apply(regs, &t) == HAL_OK, "configuration mode");
    CHECK(regs[nbtp] == 0x26018A13u, "NBTP 0x%08X", regs[nbtp]);
    before[nbtp] = regs[nbtp];
    CHECK(memcmp(regs, before, sizeof regs) == 0, "other registers changed");
    fdcan_timing bad = {1, 10, 5, 6, 0};
    CHECK(fdcan_timing_apply(regs, &bad) == HAL_ERR_ARG, "bad timing");
    CHECK(fdcan_timing_apply(NULL, &t) == HAL_ERR_ARG, "NULL regs");
}

static void test_filter_encode(void)
{
    uint32_t w = 0;
    /* RM0440 table 402/403: SFT 31:30, SFEC 29:27, SFID1 26:16, bits 15:11 reserved, SFID2
     * 10:0. */
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_CLASSIC, FDCAN_SFEC_FIFO0, 0x123, 0x7FF, &w) ==
                  HAL_OK &&
              w == 0x892307FFu,
          "classic 0x%08X", w);
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_RANGE, FDCAN_SFEC_REJECT, 0x100, 0x1FF, &w) == HAL_OK &&
              w == 0x190001FFu,
          "range 0x%08X", w);
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_DUAL, FDCAN_SFEC_FIFO1, 0x7FF, 0x000, &w) == HAL_OK &&
              w == 0x57FF0000u,
          "dual 0x%08X", w);
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_DISABLED, FDCAN_SFEC_DISABLE, 0, 0, &w) == HAL_OK &&
              w == 0xC0000000u,
          "disabled 0x%08X", w);
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_CLASSIC, FDCAN_SFEC_PRIORITY_FIFO1, 0x555, 0x2AA, &w) ==
                  HAL_OK &&
              w == 0xB55502AAu,
          "priority 0x%08X", w);
    /* Every id and action round-trips through the manual's field positions, reserved bits 0. */
    int bad = 0;
    for (uint32_t id = 0; id <= 0x7FFu; id++) {
        for (uint32_t a = 0; a <= 6u; a++) {
            if (fdcan_filter_std_encode(FDCAN_SFT_DUAL, (fdcan_sfec)a, (uint16_t)id,
                                        (uint16_t)(0x7FFu - id), &w) != HAL_OK ||
                (w >> 30) != 1u || ((w >> 27) & 7u) != a || ((w >> 16) & 0x7FFu) != id ||
                (w & 0x7FFu) != 0x7FFu - id || (w & 0xF800u) != 0u) {
                bad++;
            }
        }
    }
    CHECK(bad == 0, "%d encodings off", bad);
    w = 0xDEADBEEFu;
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_DUAL, FDCAN_SFEC_FIFO0, 0x800, 0, &w) == HAL_ERR_ARG,
          "id1 12 bits");
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_DUAL, FDCAN_SFEC_FIFO0, 0, 0x800, &w) == HAL_ERR_ARG,
          "id2 12 bits");
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_RANGE, FDCAN_SFEC_FIFO0, 0x200, 0x1FF, &w) ==
              HAL_ERR_ARG,
          "empty range");
    CHECK(fdcan_filter_std_encode((fdcan_sft)4, FDCAN_SFEC_FIFO0, 0, 0, &w) == HAL_ERR_ARG,
          "type 4");
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_DUAL, (fdcan_sfec)7, 0, 0, &w) == HAL_ERR_ARG,
          "SFEC 111 not used");
    CHECK(w == 0xDEADBEEFu, "output written on error");
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_DUAL, FDCAN_SFEC_FIFO0, 0, 0, NULL) == HAL_ERR_ARG,
          "NULL");
}

#define NMRAM (FDCAN_MRAM_SIZE / 4u)

static void test_filter_install(void)
{
    uint32_t regs[NREGS];
    uint32_t mram[NMRAM];
    uint32_t words[2];
    const uint32_t gfc = FDCAN_RXGFC / 4u;
    CHECK(NMRAM == 212u, "message RAM 212 words per instance");
    fill(regs, NREGS, 0x11000000u);
    fill(mram, NMRAM, 0xDE000000u);
    /* LSE = 3, F0OM (bit 9), RRFS: must survive. ANFS = 1 and LSS = 5 are replaced. */
    regs[gfc] = (3u << 24) | (1u << 9) | (1u << 1) | (1u << 4) | (5u << 16);
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_CLASSIC, FDCAN_SFEC_FIFO0, 0x123, 0x7F0, &words[0]) ==
              HAL_OK,
          "enc 0");
    CHECK(fdcan_filter_std_encode(FDCAN_SFT_DUAL, FDCAN_SFEC_FIFO1, 0x001, 0x002, &words[1]) ==
              HAL_OK,
          "enc 1");
    regs[FDCAN_CCCR / 4u] = 1u;
    CHECK(fdcan_filter_std_install(regs, mram, words, 2, 1) == HAL_ERR_STATE, "not configurable");
    CHECK(mram[0] == 0xDE000000u && ((regs[gfc] >> 16) & 0x1Fu) == 5u, "touched when refused");
    regs[FDCAN_CCCR / 4u] = 3u;
    CHECK(fdcan_filter_std_install(regs, mram, words, 2, 1) == HAL_OK, "install");
    CHECK(mram[0] == words[0] && mram[1] == words[1], "filter words");
    int off = 0;
    for (uint32_t i = 2; i < 28u; i++) {
        off += mram[i] != 0xC0000000u;
    }
    for (uint32_t i = 28; i < NMRAM; i++) {
        off += mram[i] != 0xDE000000u + i; /* extended filters, FIFOs, TX: untouched */
    }
    CHECK(off == 0, "%d words outside the standard list", off);
    CHECK(((regs[gfc] >> 16) & 0x1Fu) == 2u, "LSS %u", (regs[gfc] >> 16) & 0x1Fu);
    CHECK(((regs[gfc] >> 4) & 3u) == 2u, "ANFS reject");
    CHECK(((regs[gfc] >> 24) & 0xFu) == 3u && (regs[gfc] & (1u << 9)) && (regs[gfc] & 2u),
          "other RXGFC fields kept: 0x%08X", regs[gfc]);
    CHECK(fdcan_filter_std_install(regs, mram, words, 0, 0) == HAL_OK && mram[0] == 0xC0000000u &&
              ((regs[gfc] >> 16) & 0x1Fu) == 0u && ((regs[gfc] >> 4) & 3u) == 0u,
          "empty list, accept into FIFO 0");
    uint32_t many[29];
    memset(many, 0, sizeof many);
    CHECK(fdcan_filter_std_install(regs, mram, many, 28, 0) == HAL_OK, "28 filters");
    CHECK(fdcan_filter_std_install(regs, mram, many, 29, 0) == HAL_ERR_ARG, "29 filters");
    CHECK(fdcan_filter_std_install(NULL, mram, words, 1, 0) == HAL_ERR_ARG, "NULL regs");
    CHECK(fdcan_filter_std_install(regs, NULL, words, 1, 0) == HAL_ERR_ARG, "NULL mram");
    CHECK(fdcan_filter_std_install(regs, mram, NULL, 1, 0) == HAL_ERR_ARG, "NULL words");
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_timing_table),     TEST(test_timing_known),   TEST(test_timing_errors),
        TEST(test_timing_tolerance), TEST(test_nbtp_layout),    TEST(test_apply_registers),
        TEST(test_filter_encode),    TEST(test_filter_install),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
