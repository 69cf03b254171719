/* SPDX-License-Identifier: MIT */
/**
 * @file test_canp.c
 * @brief Tests of the CAN protocol (firmware/canp): published CRC and E2E values, every
 *        frame through the C decoder and through docs/cardan.dbc read by an independent
 *        parser (host_tests/dbc.c), commands and their errors, receiver checks, the
 *        quaternion error bound, and the bus-load table of docs/protocol.md.
 */
#include "canp.h"
#include "dbc.h"
#include "fw_int.h"
#include "testlib.h"

#include <math.h>
#include <stdint.h>

#define DBC_PATH      "docs/cardan.dbc"
#define PROTOCOL_PATH "docs/protocol.md"
#define DBC_NODES     8 /* docs/cardan.dbc lists nodes 1..8 */

/* ---- small deterministic PRNG (xorshift64*) ---- */
static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static uint64_t rng_u64(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return rng_state * 0x2545F4914F6CDD1Dull;
}
static uint32_t rng_below(uint32_t n)
{
    return (uint32_t)(rng_u64() % n);
}
static double rng_unit(void)
{
    return (double)(rng_u64() >> 11) * 0x1p-53;
}
static double rng_gauss(void)
{
    double u = rng_unit(), v = rng_unit();
    if (u < 1e-300) {
        u = 1e-300;
    }
    return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

/* ---- independent references ---- */

/* E2E profile 1 CRC as a bit-serial division of the message polynomial (data ID low,
 * data ID high, bytes 1..7) with a zero register: written from the profile's definition
 * (Crc_CalculateCRC8 chained with start 0xFF, final ^ 0xFF), not from firmware code. */
static uint8_t ref_p01_crc(uint16_t data_id, const uint8_t *d)
{
    uint8_t msg[9];
    msg[0] = (uint8_t)(data_id & 0xFF);
    msg[1] = (uint8_t)(data_id >> 8);
    memcpy(msg + 2, d + 1, 7);
    unsigned reg = 0;
    for (int i = 0; i < 9; i++) {
        for (int b = 7; b >= 0; b--) {
            unsigned in = ((unsigned)msg[i] >> b) & 1u;
            unsigned top = (reg >> 7) & 1u;
            reg = (reg << 1) & 0xFFu;
            if ((top ^ in) != 0u) {
                reg ^= 0x1Du;
            }
        }
    }
    return (uint8_t)reg;
}

/* floored modulo into (-18000, 18000] */
static long ref_wrap(long v)
{
    long r = v % 36000;
    if (r < 0) {
        r += 36000;
    }
    if (r > 18000) {
        r -= 36000;
    }
    return r;
}

/* ---- CRC and E2E ---- */

static void test_crc8_published_check_values(void)
{
    /* CRC-8/SAE-J1850 catalogue check value, and the AUTOSAR CRC specification's
       example table for the 8-bit SAE J1850 routine */
    const uint8_t check[] = "123456789";
    CHECK(canp_crc8_j1850(check, 9) == 0x4B, "check 0x%02x", canp_crc8_j1850(check, 9));
    static const struct {
        size_t n;
        uint8_t crc;
        uint8_t d[9];
    } v[] = {
        {4, 0x59, {0x00, 0x00, 0x00, 0x00}},
        {3, 0x37, {0xF2, 0x01, 0x83}},
        {4, 0x79, {0x0F, 0xAA, 0x00, 0x55}},
        {4, 0xB8, {0x00, 0xFF, 0x55, 0x11}},
        {9, 0xCB, {0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}},
        {3, 0x8C, {0x92, 0x6B, 0x55}},
        {4, 0x74, {0xFF, 0xFF, 0xFF, 0xFF}},
    };
    for (size_t i = 0; i < TEST_COUNT(v); i++) {
        uint8_t c = canp_crc8_j1850(v[i].d, v[i].n);
        CHECK(c == v[i].crc, "vector %zu: 0x%02x, want 0x%02x", i, c, v[i].crc);
    }
    CHECK(canp_crc8_j1850(NULL, 0) == 0x00, "empty: init ^ xorout = 0");
}

/* Every two-byte message (every register state before the second byte, every byte)
 * against the bitwise definition of the CRC (MSB first, polynomial 0x1D). */
static void test_crc8_every_state_and_byte(void)
{
    int bad = 0;
    for (unsigned b0 = 0; b0 < 256u; b0++) {
        for (unsigned b1 = 0; b1 < 256u; b1++) {
            const uint8_t d[2] = {(uint8_t)b0, (uint8_t)b1};
            unsigned crc = 0xFFu;
            for (int i = 0; i < 2; i++) {
                crc ^= d[i];
                for (int k = 0; k < 8; k++) {
                    crc = (crc & 0x80u) ? ((crc << 1) ^ 0x1Du) & 0xFFu : (crc << 1) & 0xFFu;
                }
            }
            crc ^= 0xFFu;
            bad += canp_crc8_j1850(d, 2) != crc;
        }
    }
    CHECK(bad == 0, "%d of 65536 two-byte messages differ from the bitwise CRC", bad);
}

static void test_e2e_p01_published_examples(void)
{
    /* E2E profile 1, DataIDMode BOTH, data ID 0x123, CRC in byte 0, counter in the low
       nibble of byte 1, 7 data bytes: all zero -> 0xCC; counter 1 -> 0x91 (examples of an
       independent open-source E2E library's test suite) */
    uint8_t d[8] = {0};
    CHECK(canp_e2e_crc(0x123, d, 8) == 0xCC, "counter 0: 0x%02x", canp_e2e_crc(0x123, d, 8));
    d[1] = 0x01;
    CHECK(canp_e2e_crc(0x123, d, 8) == 0x91, "counter 1: 0x%02x", canp_e2e_crc(0x123, d, 8));
    /* the CRC byte itself is not covered */
    d[0] = 0x55;
    CHECK(canp_e2e_crc(0x123, d, 8) == 0x91, "byte 0 excluded");
    /* random payloads against the bit-serial reference */
    int bad = 0;
    for (int i = 0; i < 20000; i++) {
        for (int k = 0; k < 8; k++) {
            d[k] = (uint8_t)rng_u64();
        }
        uint16_t id = (uint16_t)rng_below(0x800);
        if (canp_e2e_crc(id, d, 8) != ref_p01_crc(id, d)) {
            bad++;
        }
    }
    CHECK(bad == 0, "%d random payloads differ from the reference", bad);
    CHECK(canp_e2e_crc(0x123, NULL, 8) == 0, "NULL payload");
    CHECK(canp_data_id(0x181) == 0x181 && canp_data_id(0x7FF) == 0x7FF, "data ID = CAN id");
}

static void test_alive_and_sample_counters_wrap(void)
{
    CHECK(canp_alive_next(0) == 1 && canp_alive_next(13) == 14, "increment");
    CHECK(canp_alive_next(14) == 0, "14 wraps to 0 (15 is never used)");
    CHECK(canp_sample_next(65533) == 65534, "sample increment");
    CHECK(canp_sample_next(65534) == 0, "sample wraps at 65535");
    CHECK(canp_sample_next(CANP_SAMPLE_NONE) == 0, "first sample is 0");
    /* alive = sample mod 15 advances by one through the sample counter's wrap */
    uint16_t s = 65530;
    for (int i = 0; i < 40; i++) {
        uint16_t n = canp_sample_next(s);
        CHECK(canp_alive_of_sample(n) == canp_alive_next(canp_alive_of_sample(s)),
              "alive continuity at sample %u", s);
        s = n;
    }
    CHECK(CANP_SAMPLE_MOD % CANP_ALIVE_MOD == 0, "65535 is a multiple of 15");
}

/* ---- identifiers ---- */

static void test_ids_unique_for_all_node_ids(void)
{
    static uint8_t used[0x800];
    memset(used, 0, sizeof(used));
    int collisions = 0, count = 0;
    for (int k = 0; k < (int)CANP_KIND_COUNT; k++) {
        for (int n = 1; n <= 127; n++) {
            uint32_t id = canp_id((canp_kind)k, (uint8_t)n);
            CHECK(id != 0 && id <= 0x7FF, "kind %d node %d: id 0x%x", k, n, id);
            if (id == 0 || id > 0x7FF) {
                continue;
            }
            collisions += used[id];
            used[id] = 1;
            count++;
            canp_kind pk;
            uint8_t pn;
            CHECK(canp_id_parse(id, 0, &pk, &pn) == CANP_OK && pk == (canp_kind)k && pn == n,
                  "parse 0x%x", id);
        }
    }
    uint32_t bc = canp_id(CANP_KIND_CMD, CANP_NODE_BROADCAST);
    CHECK(bc == 0x600, "broadcast 0x%x", bc);
    collisions += used[bc];
    CHECK(collisions == 0 && count == 6 * 127, "%d collisions among %d ids", collisions, count);
    /* CANopen's NMT (0x000), SYNC (0x080) and TIME (0x100) stay free */
    CHECK(!used[0x000] && !used[0x080] && !used[0x100], "NMT/SYNC/TIME free");
    test_figure("identifiers", "%d node ids x 6 kinds + broadcast = %d distinct", 127, count + 1);
    /* invalid arguments */
    CHECK(canp_id(CANP_KIND_ANGLES, 0) == 0, "node 0 only for CMD");
    CHECK(canp_id(CANP_KIND_STATUS, 128) == 0, "node 128");
    CHECK(canp_id(CANP_KIND_COUNT, 1) == 0, "bad kind");
    canp_kind k;
    uint8_t n;
    CHECK(canp_id_parse(0x181, CANP_FRAME_EXT, &k, &n) == CANP_ERR_NOT_PROTOCOL, "extended");
    CHECK(canp_id_parse(0x700, 0, &k, &n) == CANP_ERR_NOT_PROTOCOL, "status of node 0");
    CHECK(canp_id_parse(0x080, 0, &k, &n) == CANP_ERR_NOT_PROTOCOL, "SYNC");
    CHECK(canp_id_parse(0x201, 0, &k, &n) == CANP_ERR_NOT_PROTOCOL, "free function code");
    CHECK(canp_id_parse(0x800, 0, &k, &n) == CANP_ERR_NOT_PROTOCOL, "beyond 11 bits");
    CHECK(canp_id_parse(0x181, 0, NULL, &n) == CANP_ERR_ARG, "NULL");
}

/* ---- angles ---- */

static canp_angles random_angles(void)
{
    canp_angles a;
    memset(&a, 0, sizeof(a));
    static const int32_t edge[] = {0,     1,      -1,     17999,  18000,   -17999,  -18000,
                                   18001, -18001, 35999,  36000,  -36000,  54000,   -54000,
                                   89999, -90000, 123456, -98765, 2147483, -2147483};
    int32_t *f[3] = {&a.phi_cdeg, &a.theta_cdeg, &a.psi_cdeg};
    for (int i = 0; i < 3; i++) {
        *f[i] = (rng_below(4) == 0) ? edge[rng_below(TEST_COUNT(edge))]
                                    : (int32_t)rng_below(400000) - 200000;
    }
    a.lock = (uint8_t)rng_below(3);
    a.alt = (uint8_t)rng_below(2);
    a.invalid = (uint8_t)(rng_below(8) == 0);
    a.alive = (uint8_t)rng_below(15);
    return a;
}

static void test_angles_roundtrip_and_wrap(void)
{
    for (int i = 0; i < 20000; i++) {
        canp_angles a = random_angles();
        uint8_t node = (uint8_t)(1 + rng_below(127));
        int joint = (int)rng_below(2);
        canp_frame f;
        canp_status st = joint ? canp_encode_joint(&a, node, &f) : canp_encode_angles(&a, node, &f);
        CHECK(st == CANP_OK, "encode %d", st);
        CHECK(f.id == (joint ? 0x380u : 0x180u) + node && f.len == 8 && f.flags == 0, "frame");
        CHECK(f.data[0] == ref_p01_crc((uint16_t)f.id, f.data), "E2E CRC");
        canp_msg m;
        st = canp_decode(&f, &m);
        CHECK(st == CANP_OK, "decode %d", st);
        CHECK(m.kind == (joint ? CANP_KIND_JOINT : CANP_KIND_ANGLES) && m.node_id == node, "kind");
        const canp_angles *d = &m.u.angles;
        long ephi = a.invalid ? CANP_CDEG_NA : ref_wrap(a.phi_cdeg);
        long eth = a.invalid ? CANP_CDEG_NA : ref_wrap(a.theta_cdeg);
        long eps = a.invalid ? CANP_CDEG_NA : ref_wrap(a.psi_cdeg);
        CHECK(d->phi_cdeg == ephi && d->theta_cdeg == eth && d->psi_cdeg == eps,
              "angles %ld %ld %ld -> %d %d %d", (long)a.phi_cdeg, (long)a.theta_cdeg,
              (long)a.psi_cdeg, d->phi_cdeg, d->theta_cdeg, d->psi_cdeg);
        CHECK(d->lock == a.lock && d->alt == a.alt && d->invalid == a.invalid &&
                  d->alive == a.alive,
              "flags");
    }
    /* wrap edges exactly */
    CHECK(canp_cdeg_wrap(18000) == 18000 && canp_cdeg_wrap(-18000) == 18000, "+-180 -> +180");
    CHECK(canp_cdeg_wrap(18001) == -17999 && canp_cdeg_wrap(-17999) == -17999, "just past");
    CHECK(canp_cdeg_wrap(INT32_MAX) == ref_wrap(INT32_MAX), "INT32_MAX");
    CHECK(canp_cdeg_wrap(INT32_MIN) == ref_wrap((long)INT32_MIN), "INT32_MIN");
}

static void test_angles_unwrap_by_nearest(void)
{
    /* a continuous angle, random steps below 180 degrees, rebuilt from the wire */
    int32_t truth = 0, rebuilt = 0;
    int bad = 0;
    for (int i = 0; i < 100000; i++) {
        truth += (int32_t)rng_below(35999) - 17999;
        int16_t w = canp_cdeg_wrap(truth);
        rebuilt = canp_cdeg_unwrap(rebuilt, w);
        bad += rebuilt != truth;
    }
    CHECK(bad == 0, "%d samples off", bad);
    CHECK(canp_cdeg_unwrap(17000, -17000) == 19000, "across +180");
    CHECK(canp_cdeg_unwrap(-40000, 17000) == -55000, "negative turns");
    CHECK(canp_cdeg_unwrap(0, 18000) == 18000, "tie goes up");
}

static void test_cdeg_from_rad_rounds_half_away(void)
{
    int bad = 0;
    for (int i = 0; i < 200000; i++) {
        float r = (float)((rng_unit() * 2.0 - 1.0) * (i < 100000 ? 4.0 : 2000.0));
        int16_t got;
        if (canp_cdeg_from_rad_f(r, &got) != CANP_OK) {
            bad++;
            continue;
        }
        long double x = (long double)r * 18000.0L / 3.14159265358979323846264338327950288L;
        long double ax = fabsl(x);
        long t = (long)floorl(ax + 0.5L);
        long ref = ref_wrap(x < 0 ? -t : t);
        if (fabsl(ax - floorl(ax) - 0.5L) < 1e-9L) {
            continue; /* a tie to within 1e-9 cdeg: either neighbour is acceptable */
        }
        bad += got != ref;
    }
    CHECK(bad == 0, "%d conversions differ from the long double reference", bad);
    int16_t v;
    CHECK(canp_cdeg_from_rad_f(3.14159265f, &v) == CANP_OK && v == 18000, "pi: %d", v);
    CHECK(canp_cdeg_from_rad_f(-3.14159265f, &v) == CANP_OK && v == 18000, "-pi -> +180");
    CHECK(canp_cdeg_from_rad_f(NAN, &v) == CANP_ERR_ARG, "NaN");
    CHECK(canp_cdeg_from_rad_f(INFINITY, &v) == CANP_ERR_ARG, "inf");
    CHECK(canp_cdeg_from_rad_f(4e5f, &v) == CANP_ERR_ARG, "too large");
    CHECK(canp_cdeg_from_rad_f(1.0f, NULL) == CANP_ERR_ARG, "NULL");
}

/* ---- quaternion ---- */

/* rotation angle (rad) between unit quaternions a and b, long double */
static long double quat_angle(const long double a[4], const long double b[4])
{
    long double dot = 0, dm = 0, dp = 0;
    for (int i = 0; i < 4; i++) {
        dot += a[i] * b[i];
    }
    long double s = dot < 0 ? -1.0L : 1.0L;
    for (int i = 0; i < 4; i++) {
        long double m = a[i] - s * b[i], p = a[i] + s * b[i];
        dm += m * m;
        dp += p * p;
    }
    return 4.0L * atan2l(sqrtl(dm), sqrtl(dp));
}

/* Bound derived in protocol.md: each sent component is off by at most 2^-16, the
   recomputed one by at most 3 * 2^-16 (largest >= 1/2), so |dq| <= sqrt(12) 2^-16 and the
   rotation angle <= 2 |dq| = 2 sqrt(12) 2^-16 = 1.057e-4 rad (first order); float
   arithmetic adds < 1e-6. */
#define QUAT_BOUND_RAD (2.0 * 3.4641016151377544 * 0x1p-16 + 1e-6)

static void test_quat_smallest_three_error_bound(void)
{
    long double worst = 0;
    int bad = 0;
    const int n = 200000;
    for (int i = 0; i < n; i++) {
        canp_quat in;
        memset(&in, 0, sizeof(in));
        double g[4], nn = 0;
        const int zero_at = (i % 7 == 0) ? (int)rng_below(4) : -1; /* a zero component */
        for (int k = 0; k < 4; k++) {
            g[k] = (k == zero_at) ? 0.0 : rng_gauss();
            nn += g[k] * g[k];
        }
        double scale = (i % 5 == 0) ? 1000.0 : (i % 5 == 1 ? 1e-3 : 1.0);
        for (int k = 0; k < 4; k++) {
            in.q[k] = (float)(g[k] / sqrt(nn) * scale);
        }
        in.alive = (uint8_t)(i % 15);
        canp_frame f;
        canp_status est = canp_encode_quat(&in, 5, &f);
        canp_msg m;
        canp_status dst = est == CANP_OK ? canp_decode(&f, &m) : est;
        if (est != CANP_OK || dst != CANP_OK || m.kind != CANP_KIND_QUAT) {
            CHECK(0, "q %g %g %g %g: encode %d decode %d", (double)in.q[0], (double)in.q[1],
                  (double)in.q[2], (double)in.q[3], est, dst);
            bad++;
            continue;
        }
        long double a[4], b[4], na = 0, nb = 0;
        for (int k = 0; k < 4; k++) {
            a[k] = in.q[k];
            b[k] = m.u.quat.q[k];
            na += a[k] * a[k];
            nb += b[k] * b[k];
        }
        for (int k = 0; k < 4; k++) {
            a[k] /= sqrtl(na);
        }
        CHECK(fabsl(nb - 1.0L) < 1e-6L, "decoded |q|^2 = %Lg", nb);
        long double ang = quat_angle(a, b);
        if (ang > worst) {
            worst = ang;
        }
        /* the dropped (largest) component is sent positive */
        int big = (f.data[1] >> 4) & 3;
        CHECK(m.u.quat.q[big] >= 0.0f, "largest >= 0");
        CHECK(m.u.quat.alive == in.alive && m.u.quat.invalid == 0, "flags");
    }
    CHECK(bad == 0, "%d encode/decode failures", bad);
    CHECK(worst <= QUAT_BOUND_RAD, "worst %.3Le rad above the bound %.3e", worst, QUAT_BOUND_RAD);
    test_figure("quat error", "max %.3Le rad (%.5Lf deg) over %d random, bound %.3e rad", worst,
                worst * 57.29577951308232L, n, QUAT_BOUND_RAD);
    /* edge cases: identity, axis rotations, equal components, negative largest */
    static const float edges[][4] = {{1, 0, 0, 0},
                                     {0, 0, 0, -1},
                                     {0.5f, 0.5f, 0.5f, 0.5f},
                                     {-0.5f, 0.5f, -0.5f, 0.5f},
                                     {0.70710678f, 0.70710678f, 0, 0},
                                     {0, -0.70710678f, 0.70710678f, 0}};
    for (size_t e = 0; e < TEST_COUNT(edges); e++) {
        canp_quat in = {{edges[e][0], edges[e][1], edges[e][2], edges[e][3]}, 0, 3};
        canp_frame f;
        canp_msg m;
        CHECK(canp_encode_quat(&in, 1, &f) == CANP_OK && canp_decode(&f, &m) == CANP_OK, "edge %zu",
              e);
        long double a[4], b[4];
        for (int k = 0; k < 4; k++) {
            a[k] = edges[e][k];
            b[k] = m.u.quat.q[k];
        }
        long double na = sqrtl(a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3]);
        for (int k = 0; k < 4; k++) {
            a[k] /= na;
        }
        CHECK(quat_angle(a, b) <= QUAT_BOUND_RAD, "edge %zu angle %Lg", e, quat_angle(a, b));
    }
    /* invalid sample: fields "not available", decoded q zero */
    canp_quat inv = {{0, 0, 0, 0}, 1, 4};
    canp_frame f;
    canp_msg m;
    CHECK(canp_encode_quat(&inv, 1, &f) == CANP_OK, "invalid encodes");
    CHECK(f.data[2] == 0x00 && f.data[3] == 0x80, "NA pattern");
    CHECK(canp_decode(&f, &m) == CANP_OK && m.u.quat.invalid == 1 && m.u.quat.q[0] == 0.0f,
          "invalid decodes");
    /* errors */
    canp_quat z = {{0, 0, 0, 0}, 0, 0};
    CHECK(canp_encode_quat(&z, 1, &f) == CANP_ERR_ARG, "zero q");
    canp_quat nq = {{NAN, 0, 0, 1}, 0, 0};
    CHECK(canp_encode_quat(&nq, 1, &f) == CANP_ERR_ARG, "NaN q");
    canp_quat iq = {{INFINITY, 0, 0, 1}, 0, 0};
    CHECK(canp_encode_quat(&iq, 1, &f) == CANP_ERR_ARG, "inf q");
    canp_quat ba = {{1, 0, 0, 0}, 0, 15};
    CHECK(canp_encode_quat(&ba, 1, &f) == CANP_ERR_ARG, "alive 15");
}

/* ---- the integer QUAT encoder against an exact reference ---- */

__extension__ typedef unsigned __int128 u128;

/* 1 when raw is the exactly rounded |c| * 2^15 / sqrt(n2) (halves away from zero), checked
   on squares in 128-bit integers: (2t - 1)^2 n2 <= 2^32 c^2 < (2t + 1)^2 n2 for t = |raw|. */
static int q15_is_exact(int64_t c, u128 n2, int32_t raw)
{
    const u128 a = (u128)(c < 0 ? -c : c);
    const u128 rhs = (a * a) << 32;
    const u128 t = (u128)(raw < 0 ? -raw : raw);
    if (raw != 0 && (c == 0 || (c < 0) != (raw < 0))) {
        return 0;
    }
    if (t > 0 && (2 * t - 1) * (2 * t - 1) * n2 > rhs) {
        return 0;
    }
    return rhs < (2 * t + 1) * (2 * t + 1) * n2;
}

/* 1 when frame f is the exact smallest-three encoding of q (int64 components): Largest the
   first of the largest |q[i]|, the kept ones exactly rounded after the sign flip. */
static int quat_frame_is_exact(const canp_frame *f, const int64_t q[4])
{
    u128 n2 = 0;
    int big = 0;
    for (int i = 0; i < 4; i++) {
        const int64_t a = q[i] < 0 ? -q[i] : q[i];
        const int64_t b = q[big] < 0 ? -q[big] : q[big];
        n2 = n2 + (u128)(uint64_t)(q[i] * q[i]);
        if (a > b) {
            big = i;
        }
    }
    if (((f->data[1] >> 4) & 3) != big || (f->data[1] & 0xC0) != 0) {
        return 0;
    }
    int k = 0;
    for (int i = 0; i < 4; i++) {
        if (i == big) {
            continue;
        }
        const int16_t raw = (int16_t)(f->data[2 + 2 * k] | (f->data[3 + 2 * k] << 8));
        k++;
        if (!q15_is_exact(q[big] < 0 ? -q[i] : q[i], n2, raw)) {
            return 0;
        }
    }
    return 1;
}

/* Largest per-component difference of the kept fields of two QUAT frames (LSB); 99 when the
   dropped component differs. */
static int quat_frames_lsb(const canp_frame *a, const canp_frame *b)
{
    int d = 0;
    if (((a->data[1] >> 4) & 3) != ((b->data[1] >> 4) & 3)) {
        return 99;
    }
    for (int k = 0; k < 3; k++) {
        const int ra = (int16_t)(a->data[2 + 2 * k] | (a->data[3 + 2 * k] << 8));
        const int rb = (int16_t)(b->data[2 + 2 * k] | (b->data[3 + 2 * k] << 8));
        const int e = ra > rb ? ra - rb : rb - ra;
        d = e > d ? e : d;
    }
    return d;
}

typedef struct {
    int n, int_exact, float_exact, same, lsb1, other_big, worse, near_half;
    long double worst_rad;
} quat_census;

/* Kept components of q whose exact a 2^15 / |q| lies within 2^-9 of a half: those the
   integer encoder settles by its exact comparison of squares (the float-free estimate alone
   could round them either way). */
static int quat_near_half(const int64_t q[4])
{
    long double n2 = 0;
    int big = 0;
    for (int i = 0; i < 4; i++) {
        n2 += (long double)q[i] * (long double)q[i];
        if (llabs(q[i]) > llabs(q[big])) {
            big = i;
        }
    }
    int n = 0;
    for (int i = 0; i < 4; i++) {
        if (i != big) {
            const long double x = (long double)llabs(q[i]) * 32768.0L / sqrtl(n2);
            n += fabsl(x - floorl(x) - 0.5L) < 1.0L / 512.0L;
        }
    }
    return n;
}

/* One input: the integer encoder must be exact; the float encoder (on the float image of q)
   gives the same frame wherever its frame is the exact one of q, and stays within 1 LSB
   elsewhere (float_input_exact 0: q is not representable in float, so the largest component
   may tie in float and be another one); the decoded frame against q normalised in long
   double. */
static void quat_census_add(quat_census *c, const int32_t q[4], int float_input_exact)
{
    canp_frame fi, ff;
    canp_msg m;
    canp_quat fq;
    int64_t q64[4];
    long double a[4], b[4], na = 0;
    memset(&fq, 0, sizeof(fq));
    for (int k = 0; k < 4; k++) {
        q64[k] = q[k];
        fq.q[k] = (float)q[k];
        a[k] = (long double)q[k];
        na += a[k] * a[k];
    }
    fq.alive = (uint8_t)(c->n % 15);
    c->n++;
    if (canp_encode_quat_i32(q, 0, fq.alive, 9, &fi) != CANP_OK ||
        canp_decode(&fi, &m) != CANP_OK || canp_encode_quat(&fq, 9, &ff) != CANP_OK) {
        c->worse++;
        return;
    }
    const int ie = quat_frame_is_exact(&fi, q64);
    c->int_exact += ie;
    c->near_half += quat_near_half(q64);
    for (int k = 0; k < 4; k++) {
        a[k] /= sqrtl(na);
        b[k] = m.u.quat.q[k];
    }
    const long double ang = quat_angle(a, b);
    c->worst_rad = ang > c->worst_rad ? ang : c->worst_rad;
    const int d = quat_frames_lsb(&fi, &ff);
    c->same += memcmp(fi.data, ff.data, 8) == 0;
    c->lsb1 += d == 1;
    c->other_big += d == 99;
    if (quat_frame_is_exact(&ff, q64)) {
        c->float_exact++;
        c->worse += memcmp(fi.data, ff.data, 8) != 0; /* float exact: must be the same frame */
    } else if (d > 1 && !(d == 99 && !float_input_exact)) {
        c->worse++; /* elsewhere within 1 LSB (a float-rounded input may tie the largest) */
    }
}

static void quat_census_report(const char *what, const quat_census *c)
{
    CHECK(c->int_exact == c->n, "%s: %d of %d integer frames exactly rounded", what, c->int_exact,
          c->n);
    CHECK(c->worse == 0, "%s: %d frames beyond 1 LSB of the float encoder (or failing)", what,
          c->worse);
    CHECK(c->worst_rad <= QUAT_BOUND_RAD, "%s: decoded error %.3Le rad", what, c->worst_rad);
    CHECK(c->n < 1000 || c->near_half > 0, "%s: no component near a half", what);
    test_figure("quat i32",
                "%s: %d inputs, integer frames exactly rounded %d (kept components within 2^-9 "
                "of a half: %d); float encoder exact on %d (integer frame identical on all of "
                "them); frames identical %d, 1 LSB apart %d, other dropped component %d; "
                "decoded error max %.3Le rad (bound %.3e)",
                what, c->n, c->int_exact, c->near_half, c->float_exact, c->same, c->lsb1,
                c->other_big, c->worst_rad, QUAT_BOUND_RAD);
}

/* A random orientation rounded to Q14 (the BNO055's quaternion). */
static void rng_q14(int64_t q[4])
{
    double g[4], nn = 0;
    for (int k = 0; k < 4; k++) {
        g[k] = rng_gauss();
        nn += g[k] * g[k];
    }
    for (int k = 0; k < 4; k++) {
        q[k] = lround(g[k] / sqrt(nn) * 16384.0);
    }
}

/* fw_rsqrt_q30 (the integer encoder's 1 / sqrt) against long double: every 2^10-th input
   and the 5 inputs either side of each seed interval's ends, within its documented
   -2.1e-8 .. +1e-9 relative. */
static void test_rsqrt_q30_bound(void)
{
    long double lo = 0, hi = 0;
    long n = 0;
    for (uint64_t v = (uint64_t)1 << 30; v < ((uint64_t)1 << 32); v += 1021u) {
        for (int d = 0; d < 2; d++) {
            /* the grid point, and the interval end (multiple of 2^25) next to it */
            uint64_t u = d == 0 ? v : (v & ~(((uint64_t)1 << 25) - 1u)) + (v % 11u) - 5u;
            if (u < ((uint64_t)1 << 30) || u >= ((uint64_t)1 << 32)) {
                continue;
            }
            const long double ref = 70368744177664.0L / sqrtl((long double)u);
            const long double e = ((long double)fw_rsqrt_q30((uint32_t)u) - ref) / ref;
            lo = e < lo ? e : lo;
            hi = e > hi ? e : hi;
            n++;
        }
    }
    CHECK(lo >= -2.1e-8L && hi <= 1e-9L, "relative error %.3Le .. %.3Le", lo, hi);
    test_figure("rsqrt q30", "%ld inputs: relative error %.3Le .. %.3Le (bound -2.1e-8 .. 1e-9)", n,
                lo, hi);
    /* the ends of the domain */
    CHECK(fw_rsqrt_q30(0x40000000u) <= 0x80000000u &&
              fw_rsqrt_q30(0x40000000u) >= 0x80000000u - 50u,
          "2^30: %u", (unsigned)fw_rsqrt_q30(0x40000000u));
    CHECK(fw_rsqrt_q30(0xFFFFFFFFu) >= 0x40000000u && fw_rsqrt_q30(0xFFFFFFFFu) <= 0x40000020u,
          "2^32 - 1: %u", (unsigned)fw_rsqrt_q30(0xFFFFFFFFu));
    /* fw_bitlen_u64 at every power of two and its neighbours */
    int bad = 0;
    for (unsigned b = 0; b < 64u; b++) {
        const uint64_t p = (uint64_t)1 << b;
        bad += fw_bitlen_u64(p) != b + 1u || fw_bitlen_u64(p - 1u) != b ||
               (b > 0u && fw_bitlen_u64(p + 1u) != b + 1u);
    }
    CHECK(bad == 0 && fw_bitlen_u64(0) == 0u && fw_bitlen_u64(UINT64_MAX) == 64u,
          "bit lengths: %d wrong", bad);
}

static void test_quat_i32_integer_encoder_exact(void)
{
    quat_census cq14, cq28, cq30, cedge;
    memset(&cq14, 0, sizeof(cq14));
    memset(&cq28, 0, sizeof(cq28));
    memset(&cq30, 0, sizeof(cq30));
    memset(&cedge, 0, sizeof(cedge));
    for (int i = 0; i < 200000; i++) {
        /* BNO055 Q14 samples of random orientations, some with a zero component */
        double g[4], nn = 0;
        int32_t q[4];
        const int zero_at = (i % 7 == 0) ? (int)rng_below(4) : -1;
        for (int k = 0; k < 4; k++) {
            g[k] = k == zero_at ? 0.0 : rng_gauss();
            nn += g[k] * g[k];
        }
        for (int k = 0; k < 4; k++) {
            q[k] = (int32_t)lround(g[k] / sqrt(nn) * 16384.0);
        }
        if (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0) {
            continue;
        }
        quat_census_add(&cq14, q, 1);
    }
    for (int i = 0; i < 100000; i++) {
        /* the tared segment quaternion of the node: Q14 a times conj(Q14 b), Q28 */
        int64_t a[4], b[4];
        rng_q14(a);
        rng_q14(b);
        const int32_t q[4] = {
            (int32_t)(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]),
            (int32_t)(-a[0] * b[1] + a[1] * b[0] - a[2] * b[3] + a[3] * b[2]),
            (int32_t)(-a[0] * b[2] + a[1] * b[3] + a[2] * b[0] - a[3] * b[1]),
            (int32_t)(-a[0] * b[3] - a[1] * b[2] + a[2] * b[1] + a[3] * b[0]),
        };
        quat_census_add(&cq28, q, 0);
    }
    for (int i = 0; i < 50000; i++) {
        /* full range: |component| up to 2^30, and tiny vectors */
        double g[4], nn = 0;
        int32_t q[4];
        for (int k = 0; k < 4; k++) {
            g[k] = rng_gauss();
            nn += g[k] * g[k];
        }
        const double scale = (i % 2) ? 1073741824.0 / 1.0000001 : 40.0;
        for (int k = 0; k < 4; k++) {
            q[k] = (int32_t)lround(g[k] / sqrt(nn) * scale);
        }
        if (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0) {
            continue;
        }
        quat_census_add(&cq30, q, (i % 2) == 0);
    }
    /* edge cases: axes of both signs, equal magnitudes (ties of the largest), 45-degree
       turns, the limits 2^30, single units */
    static const int32_t edge[][4] = {
        {16384, 0, 0, 0},
        {-16384, 0, 0, 0},
        {0, 0, 0, -16384},
        {1, 0, 0, 0},
        {0, -1, 0, 0},
        {1, 1, 1, 1},
        {-1, 1, -1, 1},
        {11585, 11585, 0, 0},
        {0, -11585, 11585, 0},
        {8192, 8192, 8192, -8192},
        {1073741824, 0, 0, 0},
        {-1073741824, 1073741824, 0, 0},
        {1073741824, 1073741824, 1073741824, 1073741824},
        {1073741824, 1, -1, 1},
        {16384, 1, 0, 0},
        {16383, 16383, 1, 1},
        {2, 1, 1, 1},
        {3, -2, 2, 1},
        {268435456, 4096, 0, 0},
        {-5, -5, 5, 5},
    };
    for (size_t i = 0; i < sizeof(edge) / sizeof(edge[0]); i++) {
        quat_census_add(&cedge, edge[i], edge[i][0] < (1 << 24) && edge[i][0] > -(1 << 24));
    }
    quat_census_report("Q14 (BNO055)", &cq14);
    quat_census_report("Q28 (tared)", &cq28);
    quat_census_report("Q30 and tiny", &cq30);
    quat_census_report("edge cases", &cedge);
    /* error codes */
    canp_frame f;
    const int32_t big[4] = {0x40000001, 0, 0, 0};
    const int32_t nbig[4] = {0, 0, -0x40000001, 0};
    const int32_t zero[4] = {0, 0, 0, 0};
    const int32_t one[4] = {1, 0, 0, 0};
    CHECK(canp_encode_quat_i32(big, 0, 0, 1, &f) == CANP_ERR_ARG, "2^30 + 1");
    CHECK(canp_encode_quat_i32(nbig, 0, 0, 1, &f) == CANP_ERR_ARG, "-2^30 - 1");
    CHECK(canp_encode_quat_i32(zero, 0, 0, 1, &f) == CANP_ERR_ARG, "zero");
    CHECK(canp_encode_quat_i32(NULL, 0, 0, 1, &f) == CANP_ERR_ARG, "NULL valid");
    CHECK(canp_encode_quat_i32(one, 0, 0, 1, NULL) == CANP_ERR_ARG, "NULL out");
    CHECK(canp_encode_quat_i32(one, 0, 15, 1, &f) == CANP_ERR_ARG, "alive 15");
    CHECK(canp_encode_quat_i32(one, 2, 0, 1, &f) == CANP_ERR_ARG, "invalid 2");
    CHECK(canp_encode_quat_i32(one, 0, 0, 128, &f) == CANP_ERR_ARG, "node 128");
    canp_msg m;
    CHECK(canp_encode_quat_i32(NULL, 1, 3, 1, &f) == CANP_OK && canp_decode(&f, &m) == CANP_OK &&
              m.u.quat.invalid == 1 && m.u.quat.alive == 3,
          "invalid frame");
}

static void test_quat_q14_integer_encoder(void)
{
    /* BNO055-like input: a unit quaternion rounded to Q14; reference = that Q14 vector
       normalised in long double */
    long double worst = 0;
    int same = 0;
    const int n = 100000;
    for (int i = 0; i < n; i++) {
        double g[4], nn = 0;
        for (int k = 0; k < 4; k++) {
            g[k] = rng_gauss();
            nn += g[k] * g[k];
        }
        int16_t q14[4];
        canp_quat fq;
        memset(&fq, 0, sizeof(fq));
        long double a[4], na = 0;
        for (int k = 0; k < 4; k++) {
            q14[k] = (int16_t)lround(g[k] / sqrt(nn) * 16384.0);
            fq.q[k] = (float)q14[k];
            a[k] = q14[k];
            na += a[k] * a[k];
        }
        if (na == 0) {
            continue;
        }
        canp_frame f, ff;
        canp_msg m;
        CHECK(canp_encode_quat_q14(q14, 0, (uint8_t)(i % 15), 7, &f) == CANP_OK, "encode");
        CHECK(canp_decode(&f, &m) == CANP_OK, "decode");
        long double b[4];
        for (int k = 0; k < 4; k++) {
            a[k] /= sqrtl(na);
            b[k] = m.u.quat.q[k];
        }
        long double ang = quat_angle(a, b);
        if (ang > worst) {
            worst = ang;
        }
        fq.alive = (uint8_t)(i % 15);
        canp_encode_quat(&fq, 7, &ff);
        same += memcmp(f.data, ff.data, 8) == 0;
    }
    CHECK(worst <= QUAT_BOUND_RAD, "worst %.3Le rad", worst);
    test_figure("quat q14",
                "integer encoder: max %.3Le rad over %d; %d frames byte-identical "
                "to the float encoder",
                worst, n, same);
    int16_t z[4] = {0, 0, 0, 0};
    int16_t neg[4] = {-16384, 0, 0, 0};
    canp_frame f;
    canp_msg m;
    CHECK(canp_encode_quat_q14(z, 0, 0, 1, &f) == CANP_ERR_ARG, "zero");
    CHECK(canp_encode_quat_q14(neg, 0, 15, 1, &f) == CANP_ERR_ARG, "alive 15");
    CHECK(canp_encode_quat_q14(neg, 2, 0, 1, &f) == CANP_ERR_ARG, "invalid 2");
    CHECK(canp_encode_quat_q14(neg, 0, 0, 0, &f) == CANP_ERR_ARG, "node 0");
    CHECK(canp_encode_quat_q14(NULL, 0, 0, 1, &f) == CANP_ERR_ARG, "NULL");
    CHECK(canp_encode_quat_q14(neg, 0, 0, 1, &f) == CANP_OK && canp_decode(&f, &m) == CANP_OK &&
              m.u.quat.q[0] == 1.0f,
          "-1 -> +1 (same orientation)");
    CHECK(canp_encode_quat_q14(NULL, 1, 0, 1, &f) == CANP_OK && canp_decode(&f, &m) == CANP_OK &&
              m.u.quat.invalid == 1,
          "invalid without data");
    int16_t extreme[4] = {-32768, -32768, -32768, -32768};
    CHECK(canp_encode_quat_q14(extreme, 0, 0, 1, &f) == CANP_OK && canp_decode(&f, &m) == CANP_OK,
          "extreme input");
}

/* ---- status ---- */

static canp_status_msg random_status(uint8_t page)
{
    canp_status_msg s;
    memset(&s, 0, sizeof(s));
    s.page = page;
    s.alive = (uint8_t)rng_below(15);
    if (page == 0) {
        s.state = (uint8_t)rng_below(CANP_STATE_COUNT);
        s.outputs = (uint8_t)rng_below(8);
        s.seq = (uint8_t)rng_below(12);
        s.mode = (uint8_t)rng_below(2);
        s.path = (uint8_t)rng_below(2);
        s.tare = (uint8_t)rng_below(2);
        s.rate_hz = (uint16_t)rng_u64();
        s.calib[0] = (uint8_t)rng_u64();
        s.calib[1] = (uint8_t)rng_u64();
    } else if (page == 1) {
        s.sample = (uint16_t)rng_u64();
        s.time_us = (uint32_t)rng_u64();
    } else {
        s.sensor_errors = (uint16_t)rng_u64();
        s.tx_errors = (uint16_t)rng_u64();
        s.bad_commands = (uint16_t)rng_u64();
    }
    return s;
}

static void test_status_pages_roundtrip(void)
{
    for (int i = 0; i < 6000; i++) {
        canp_status_msg s = random_status((uint8_t)(i % 3));
        uint8_t node = (uint8_t)(1 + rng_below(127));
        canp_frame f;
        CHECK(canp_encode_status(&s, node, &f) == CANP_OK, "encode");
        CHECK(f.id == 0x700u + node && f.data[0] == ref_p01_crc((uint16_t)f.id, f.data), "id/CRC");
        canp_msg m;
        CHECK(canp_decode(&f, &m) == CANP_OK && m.kind == CANP_KIND_STATUS, "decode");
        const canp_status_msg *d = &m.u.status;
        CHECK(d->page == s.page && d->alive == s.alive && d->state == s.state &&
                  d->outputs == s.outputs && d->seq == s.seq && d->mode == s.mode &&
                  d->path == s.path && d->tare == s.tare && d->rate_hz == s.rate_hz &&
                  d->calib[0] == s.calib[0] && d->calib[1] == s.calib[1] && d->sample == s.sample &&
                  d->time_us == s.time_us && d->sensor_errors == s.sensor_errors &&
                  d->tx_errors == s.tx_errors && d->bad_commands == s.bad_commands,
              "page %u fields differ", s.page);
    }
    canp_status_msg s = random_status(0);
    canp_frame f;
    s.page = 3;
    CHECK(canp_encode_status(&s, 1, &f) == CANP_ERR_ARG, "page 3");
    s = random_status(0);
    s.seq = 12;
    CHECK(canp_encode_status(&s, 1, &f) == CANP_ERR_ARG, "seq 12");
    s.seq = 0;
    s.state = CANP_STATE_COUNT;
    CHECK(canp_encode_status(&s, 1, &f) == CANP_ERR_ARG, "state");
    s.state = 0;
    s.outputs = 8;
    CHECK(canp_encode_status(&s, 1, &f) == CANP_ERR_ARG, "outputs");
    s.outputs = 0;
    s.alive = 15;
    CHECK(canp_encode_status(&s, 1, &f) == CANP_ERR_ARG, "alive");
    s.alive = 0;
    CHECK(canp_encode_status(&s, 0, &f) == CANP_ERR_ARG, "node 0");
    CHECK(canp_encode_status(NULL, 1, &f) == CANP_ERR_ARG, "NULL");
}

/* ---- decoder errors: re-seal a tampered payload so only the field check fires ---- */

static void reseal(canp_frame *f)
{
    f->data[0] = ref_p01_crc((uint16_t)f->id, f->data);
}

static void test_decode_rejects_bad_frames(void)
{
    canp_angles a = {100, 200, 300, 0, 0, 0, 3};
    canp_frame f, g;
    canp_msg m;
    /* a CRC-valid QUAT frame no encoder makes (three kept components of 23171: their squares
     * sum to 1.5): decoded onto the unit sphere, finite, the dropped component 0 */
    {
        canp_quat q0 = {{1.0f, 0.0f, 0.0f, 0.0f}, 0, 0};
        canp_frame t;
        CHECK(canp_encode_quat(&q0, 9, &t) == CANP_OK, "encode quat");
        for (int k = 0; k < 3; k++) {
            t.data[2 + 2 * k] = (uint8_t)(23171 & 0xFF);
            t.data[3 + 2 * k] = (uint8_t)(23171 >> 8);
        }
        reseal(&t);
        CHECK(canp_decode(&t, &m) == CANP_OK && m.kind == CANP_KIND_QUAT, "tampered quat decodes");
        double n2 = 0;
        int finite = 1;
        for (int k = 0; k < 4; k++) {
            finite &= isfinite(m.u.quat.q[k]) != 0;
            n2 += (double)m.u.quat.q[k] * m.u.quat.q[k];
        }
        CHECK(finite && fabs(n2 - 1.0) < 1e-6 && m.u.quat.q[0] == 0.0f,
              "tampered quat: |q|^2 %.9f, q0 %g", n2, (double)m.u.quat.q[0]);
    }
    CHECK(canp_encode_angles(&a, 9, &f) == CANP_OK, "encode");
    g = f;
    g.len = 7;
    CHECK(canp_decode(&g, &m) == CANP_ERR_LENGTH && m.kind == CANP_KIND_ANGLES, "len 7");
    g = f;
    g.flags = CANP_FRAME_RTR;
    CHECK(canp_decode(&g, &m) == CANP_ERR_FORMAT, "RTR");
    g = f;
    g.flags = CANP_FRAME_EXT;
    CHECK(canp_decode(&g, &m) == CANP_ERR_NOT_PROTOCOL, "extended");
    g = f;
    g.flags = CANP_FRAME_FD;
    CHECK(canp_decode(&g, &m) == CANP_OK, "FD format with the same payload is accepted");
    g = f;
    g.data[3] ^= 0x10;
    CHECK(canp_decode(&g, &m) == CANP_ERR_CRC, "CRC");
    g = f;
    g.id = 0x18A; /* same payload under another node's id: masquerade */
    CHECK(canp_decode(&g, &m) == CANP_ERR_CRC, "data ID protects the identifier");
    g = f;
    g.data[1] = (uint8_t)((g.data[1] & 0xF0) | 15);
    reseal(&g);
    CHECK(canp_decode(&g, &m) == CANP_ERR_COUNTER, "counter 15");
    g = f;
    g.data[1] |= 0x30; /* lock 3 */
    reseal(&g);
    CHECK(canp_decode(&g, &m) == CANP_ERR_FIELD, "lock 3");
    g = f;
    g.data[2] = 0x50; /* phi raw 0x4650 = 18000 ok; make it 0x4651 */
    g.data[3] = 0x46;
    reseal(&g);
    CHECK(canp_decode(&g, &m) == CANP_OK && m.u.angles.phi_cdeg == 18000, "180.00 ok");
    g.data[2] = 0x51;
    reseal(&g);
    CHECK(canp_decode(&g, &m) == CANP_ERR_FIELD, "180.01 out of range");
    /* quaternion component beyond 1/sqrt(2) */
    canp_quat q = {{1, 0, 0, 0}, 0, 0};
    CHECK(canp_encode_quat(&q, 9, &f) == CANP_OK, "quat");
    f.data[2] = 0x84; /* 0x5A84 = 23172 */
    f.data[3] = 0x5A;
    reseal(&f);
    CHECK(canp_decode(&f, &m) == CANP_ERR_FIELD, "component too large");
    f.data[2] = 0x83; /* 23171 accepted */
    reseal(&f);
    CHECK(canp_decode(&f, &m) == CANP_OK, "23171 accepted");
    /* status: unknown page, state, seq */
    canp_status_msg s = random_status(0);
    CHECK(canp_encode_status(&s, 9, &f) == CANP_OK, "status");
    g = f;
    g.data[1] = (uint8_t)((g.data[1] & 0x0F) | 0x30);
    reseal(&g);
    CHECK(canp_decode(&g, &m) == CANP_ERR_FIELD, "page 3");
    g = f;
    g.data[3] = (uint8_t)((g.data[3] & 0xF0) | 12);
    reseal(&g);
    CHECK(canp_decode(&g, &m) == CANP_ERR_FIELD, "seq 12");
    g = f;
    g.data[2] = (uint8_t)((g.data[2] & 0xF0) | 4);
    reseal(&g);
    CHECK(canp_decode(&g, &m) == CANP_ERR_FIELD, "state 4");
    /* ack with an unknown result */
    canp_ack ak;
    memset(&ak, 0, sizeof(ak));
    ak.code = CANP_CMD_TARE;
    CHECK(canp_encode_ack(&ak, 9, &f) == CANP_OK, "ack");
    f.data[2] = CANP_RES_COUNT;
    CHECK(canp_decode(&f, &m) == CANP_ERR_FIELD, "result 9");
    CHECK(canp_decode(NULL, &m) == CANP_ERR_ARG && canp_decode(&f, NULL) == CANP_ERR_ARG, "NULL");
}

static void test_encoders_reject_bad_arguments(void)
{
    canp_frame f;
    memset(&f, 0xA5, sizeof(f));
    canp_frame before = f;
    canp_angles a = {0, 0, 0, 0, 0, 0, 0};
    CHECK(canp_encode_angles(&a, 0, &f) == CANP_ERR_ARG, "node 0");
    CHECK(canp_encode_angles(&a, 128, &f) == CANP_ERR_ARG, "node 128");
    a.lock = 3;
    CHECK(canp_encode_angles(&a, 1, &f) == CANP_ERR_ARG, "lock 3");
    a.lock = 0;
    a.alt = 2;
    CHECK(canp_encode_joint(&a, 1, &f) == CANP_ERR_ARG, "alt 2");
    a.alt = 0;
    a.invalid = 2;
    CHECK(canp_encode_angles(&a, 1, &f) == CANP_ERR_ARG, "invalid 2");
    a.invalid = 0;
    a.alive = 15;
    CHECK(canp_encode_angles(&a, 1, &f) == CANP_ERR_ARG, "alive 15");
    CHECK(canp_encode_angles(NULL, 1, &f) == CANP_ERR_ARG, "NULL in");
    CHECK(canp_encode_angles(&a, 1, NULL) == CANP_ERR_ARG, "NULL out");
    CHECK(memcmp(&f, &before, sizeof(f)) == 0, "out untouched on error");
    canp_command c;
    memset(&c, 0, sizeof(c));
    c.code = 0x42;
    CHECK(canp_encode_command(&c, 1, &f) == CANP_ERR_ARG, "unknown code");
    c.code = CANP_CMD_SET_RATE;
    c.rate_hz = 0;
    CHECK(canp_encode_command(&c, 1, &f) == CANP_ERR_ARG, "rate 0");
    c.rate_hz = 100;
    CHECK(canp_encode_command(&c, 128, &f) == CANP_ERR_ARG, "node 128");
    canp_ack k;
    memset(&k, 0, sizeof(k));
    k.result = CANP_RES_COUNT;
    CHECK(canp_encode_ack(&k, 1, &f) == CANP_ERR_ARG, "result");
    k.result = 0;
    k.code = CANP_CMD_GET_CONFIG;
    k.seq = 12;
    CHECK(canp_encode_ack(&k, 1, &f) == CANP_ERR_ARG, "config seq");
    k.seq = 0;
    k.code = CANP_CMD_IDENTIFY;
    k.caps = 8;
    CHECK(canp_encode_ack(&k, 1, &f) == CANP_ERR_ARG, "caps");
    CHECK(canp_encode_ack(&k, 0, &f) == CANP_ERR_ARG, "ack node 0");
    CHECK(memcmp(&f, &before, sizeof(f)) == 0, "out untouched on error");
}

/* ---- CRC detection ---- */

static void test_crc_detects_all_single_and_double_bit_errors(void)
{
    long missed1 = 0, missed2 = 0, tried3 = 0, missed3 = 0;
    for (int t = 0; t < 40; t++) {
        canp_frame f;
        uint8_t node = (uint8_t)(1 + rng_below(127));
        if (t % 4 == 0) {
            canp_angles a = random_angles();
            canp_encode_angles(&a, node, &f);
        } else if (t % 4 == 1) {
            canp_quat q = {{(float)rng_gauss(), (float)rng_gauss(), (float)rng_gauss(), 1.0f},
                           0,
                           (uint8_t)rng_below(15)};
            canp_encode_quat(&q, node, &f);
        } else if (t % 4 == 2) {
            canp_angles a = random_angles();
            canp_encode_joint(&a, node, &f);
        } else {
            canp_status_msg s = random_status((uint8_t)rng_below(3));
            canp_encode_status(&s, node, &f);
        }
        for (int i = 0; i < 64; i++) {
            canp_frame g = f;
            g.data[i / 8] ^= (uint8_t)(1u << (i % 8));
            canp_msg m;
            canp_rx_node rx;
            canp_rx_init(&rx, node);
            missed1 += canp_decode(&g, &m) == CANP_OK;
            missed1 += canp_rx_check(&rx, &g, NULL) != CANP_RX_CORRUPT;
            for (int j = i + 1; j < 64; j++) {
                canp_frame h = g;
                h.data[j / 8] ^= (uint8_t)(1u << (j % 8));
                missed2 += h.data[0] == ref_p01_crc((uint16_t)h.id, h.data);
                for (int k = j + 1; k < 64; k += 7) {
                    canp_frame e = h;
                    e.data[k / 8] ^= (uint8_t)(1u << (k % 8));
                    tried3++;
                    missed3 += e.data[0] == ref_p01_crc((uint16_t)e.id, e.data);
                }
            }
        }
    }
    CHECK(missed1 == 0, "%ld single-bit errors undetected", missed1);
    CHECK(missed2 == 0, "%ld double-bit errors undetected", missed2);
    test_figure("crc", "all 1- and 2-bit errors detected; 3-bit: %ld of %ld undetected (%.2f%%)",
                missed3, tried3, 100.0 * (double)missed3 / (double)tried3);
}

/* ---- receiver check ---- */

static canp_frame angles_frame(uint8_t node, uint8_t alive)
{
    canp_angles a = {1000, -2000, 3000, 0, 0, 0, alive};
    canp_frame f;
    canp_encode_angles(&a, node, &f);
    return f;
}

static void test_rx_check_lost_repeated_corrupt(void)
{
    canp_rx_node rx;
    uint8_t lost = 99;
    CHECK(canp_rx_init(&rx, 3) == CANP_OK, "init");
    CHECK(canp_rx_init(&rx, 0) == CANP_ERR_ARG && canp_rx_init(NULL, 3) == CANP_ERR_ARG, "args");
    canp_rx_init(&rx, 3);
    canp_frame f = angles_frame(3, 5);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_FIRST && lost == 0, "first");
    f = angles_frame(3, 6);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_OK, "next");
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_REPEATED, "repeated");
    f = angles_frame(3, 10);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_LOST && lost == 3, "lost 3: %u", lost);
    /* wrap 14 -> 0 is in sequence, and a gap across the wrap counts right */
    f = angles_frame(3, 14);
    canp_rx_check(&rx, &f, &lost);
    CHECK(lost == 3, "lost 11..13");
    f = angles_frame(3, 0);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_OK && lost == 0, "wrap 14 -> 0");
    f = angles_frame(3, 13);
    canp_rx_check(&rx, &f, &lost);
    CHECK(lost == 12, "lost 12: %u", lost);
    f = angles_frame(3, 2);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_LOST && lost == 3, "lost 14, 0, 1");
    /* corrupt frames do not move the state */
    canp_frame g = angles_frame(3, 3);
    g.data[5] ^= 0x01;
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_CORRUPT, "corrupt");
    g = angles_frame(3, 3);
    g.data[1] = (uint8_t)((g.data[1] & 0xF0) | 15);
    reseal(&g);
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_CORRUPT, "counter 15");
    g = angles_frame(3, 3);
    g.len = 6;
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_CORRUPT, "short");
    f = angles_frame(3, 3);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_OK, "state kept through corrupt frames");
    /* separate counters per identifier; other traffic is not protected */
    canp_status_msg s = random_status(1);
    s.alive = 9;
    canp_encode_status(&s, 3, &g);
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_FIRST, "status has its own counter");
    f = angles_frame(4, 4);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_NOT_PROTECTED, "other node");
    canp_command c;
    memset(&c, 0, sizeof(c));
    c.code = CANP_CMD_IDENTIFY;
    canp_encode_command(&c, 3, &g);
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_NOT_PROTECTED, "command");
    CHECK(canp_rx_check(NULL, &g, &lost) == CANP_RX_NOT_PROTECTED, "NULL");
    /* a restart: the node counts from 0 again; its BOOT page 0 is accepted whatever the last
     * counter was (here the same, 0) and the data counters start afresh */
    canp_rx_init(&rx, 3);
    canp_status_msg st = random_status(0);
    st.state = CANP_STATE_RUN;
    st.alive = 0;
    canp_encode_status(&st, 3, &g);
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_FIRST, "status before the restart");
    f = angles_frame(3, 7);
    canp_rx_check(&rx, &f, &lost);
    st.state = CANP_STATE_BOOT;
    canp_encode_status(&st, 3, &g);
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_FIRST, "BOOT with the same counter");
    f = angles_frame(3, 0);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_FIRST && lost == 0, "data after the restart");
    st.state = CANP_STATE_INIT;
    st.alive = 1;
    canp_encode_status(&st, 3, &g);
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_OK, "status after BOOT");
    CHECK(canp_rx_check(&rx, &g, &lost) == CANP_RX_REPEATED, "INIT repeated: still dropped");
    /* only page 0 carries the state: a page 1 frame whose byte 2 reads 0 is no restart */
    canp_status_msg p1 = random_status(1);
    p1.alive = 2;
    p1.sample = 0;
    canp_encode_status(&p1, 3, &g);
    CHECK((g.data[2] & 0x0F) == 0 && canp_rx_check(&rx, &g, &lost) == CANP_RX_OK, "page 1");
    f = angles_frame(3, 1);
    CHECK(canp_rx_check(&rx, &f, &lost) == CANP_RX_OK, "data counters kept by page 1");
    /* a long run: every drop pattern of up to 13 frames is counted exactly */
    canp_rx_init(&rx, 3);
    uint16_t sample = 65000;
    long sent = 0, lost_total = 0, dropped = 0;
    for (int i = 0; i < 20000; i++) {
        sample = canp_sample_next(sample);
        if (rng_below(4) == 0 && sent > 0) {
            int run = (int)rng_below(13) + 1;
            for (int r = 0; r < run - 1; r++) {
                sample = canp_sample_next(sample);
            }
            dropped += run;
            sample = canp_sample_next(sample);
        }
        f = angles_frame(3, canp_alive_of_sample(sample));
        canp_rx_result res = canp_rx_check(&rx, &f, &lost);
        lost_total += lost;
        CHECK(res != CANP_RX_REPEATED && res != CANP_RX_CORRUPT, "result %d", res);
        sent++;
    }
    CHECK(lost_total == dropped, "counted %ld lost, dropped %ld", lost_total, dropped);
}

/* ---- commands ---- */

static int cmd_equal(const canp_command *a, const canp_command *b)
{
    return a->code == b->code && a->token == b->token && a->target == b->target &&
           a->action == b->action && a->seq == b->seq && a->rate_hz == b->rate_hz &&
           a->mode == b->mode && a->path == b->path && a->outputs == b->outputs &&
           a->kind == b->kind;
}

static void test_commands_roundtrip(void)
{
    canp_command all[] = {
        {CANP_CMD_TARE, 1, 0, 0, 0, 0, 0, 0, 0, 0},
        {CANP_CMD_TARE, 2, 0, 1, 0, 0, 0, 0, 0, 0},
        {CANP_CMD_SET_SEQ, 3, 0, 0, 11, 0, 0, 0, 0, 0},
        {CANP_CMD_SET_RATE, 4, 0, 0, 0, 1000, 0, 0, 0, 0},
        {CANP_CMD_SET_RATE, 5, 0, 0, 0, 1, 0, 0, 0, 0},
        {CANP_CMD_SET_MODE, 6, 0, 0, 0, 0, 1, 1, 0, 0},
        {CANP_CMD_SET_OUTPUT, 7, 0, 0, 0, 0, 0, 0, 7, 0},
        {CANP_CMD_STORE, 8, 0, 0, 0, 0, 0, 0, 0, 0},
        {CANP_CMD_RESET, 9, 0, 0, 0, 0, 0, 0, 0, 2},
        {CANP_CMD_IDENTIFY, 10, 0, 0, 0, 0, 0, 0, 0, 0},
        {CANP_CMD_GET_CONFIG, 255, 0, 0, 0, 0, 0, 0, 0, 0},
    };
    for (size_t i = 0; i < TEST_COUNT(all); i++) {
        for (int target = 0; target <= 2; target++) {
            canp_frame f;
            CHECK(canp_encode_command(&all[i], (uint8_t)target, &f) == CANP_OK, "encode %zu", i);
            CHECK(f.id == 0x600u + (unsigned)target && f.len == 8, "id");
            canp_command got;
            canp_status st = canp_parse_command(&f, 2, &got);
            if (target == 1) {
                CHECK(st == CANP_ERR_OTHER_NODE, "for node 1, parsed by 2: %d", st);
                continue;
            }
            canp_command want = all[i];
            want.target = (uint8_t)target;
            CHECK(st == CANP_OK && cmd_equal(&got, &want), "cmd %zu st %d", i, st);
            canp_msg m;
            CHECK(canp_decode(&f, &m) == CANP_OK && m.kind == CANP_KIND_CMD &&
                      cmd_equal(&m.u.cmd, &want),
                  "decode %zu", i);
        }
    }
    /* STORE carries "save" on the wire */
    canp_frame f;
    canp_encode_command(&all[7], 1, &f);
    CHECK(memcmp(f.data + 2, "save", 4) == 0, "save magic bytes");
}

static canp_frame cmd_bytes(uint32_t id, const char *hex8)
{
    canp_frame f;
    memset(&f, 0, sizeof(f));
    f.id = id;
    f.len = 8;
    for (int i = 0; i < 8; i++) {
        unsigned v;
        sscanf(hex8 + 2 * i, "%2x", &v);
        f.data[i] = (uint8_t)v;
    }
    return f;
}

static void test_malformed_commands_rejected_with_distinct_codes(void)
{
    static const struct {
        uint32_t id;
        const char *data;
        int len;
        uint8_t flags;
        canp_status want;
        canp_result res;
    } v[] = {
        {0x601, "0100000000000000", 8, 0, CANP_OK, CANP_RES_OK},
        {0x601, "0100000000000000", 7, 0, CANP_ERR_LENGTH, CANP_RES_BAD_LENGTH},
        {0x601, "0100000000000000", 0, 0, CANP_ERR_LENGTH, CANP_RES_BAD_LENGTH},
        {0x601, "0100000000000000", 12, CANP_FRAME_FD, CANP_ERR_LENGTH, CANP_RES_BAD_LENGTH},
        {0x601, "0000000000000000", 8, 0, CANP_ERR_CMD_UNKNOWN, CANP_RES_UNKNOWN},
        {0x601, "0A00000000000000", 8, 0, CANP_ERR_CMD_UNKNOWN, CANP_RES_UNKNOWN},
        {0x601, "FF00000000000000", 8, 0, CANP_ERR_CMD_UNKNOWN, CANP_RES_UNKNOWN},
        {0x601, "0100020000000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* tare 2 */
        {0x601, "01000000000000FF", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* reserved */
        {0x601, "02000C0000000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* seq 12 */
        {0x601, "0300000000000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* rate 0 */
        {0x601, "0300E90300000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* 1001 */
        {0x601, "0300E80300000000", 8, 0, CANP_OK, CANP_RES_OK},               /* 1000 */
        {0x601, "0400020000000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* mode 2 */
        {0x601, "0400000200000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* path 2 */
        {0x601, "0500080000000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* outputs */
        {0x601, "0600736176650000", 8, 0, CANP_OK, CANP_RES_OK},               /* "save" */
        {0x601, "0600736176660000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* "savf" */
        {0x601, "0700030000000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* reset 3 */
        {0x601, "0800010000000000", 8, 0, CANP_ERR_CMD_ARG, CANP_RES_BAD_ARG}, /* identify+arg */
        {0x601, "0800000000000000", 8, CANP_FRAME_RTR, CANP_ERR_FORMAT, CANP_RES_BAD_FORMAT},
        {0x601, "0800000000000000", 8, CANP_FRAME_FD, CANP_OK, CANP_RES_OK},
        {0x600, "0800000000000000", 8, 0, CANP_OK, CANP_RES_OK}, /* broadcast */
        {0x602, "0800000000000000", 8, 0, CANP_ERR_OTHER_NODE, CANP_RES_INTERNAL},
        {0x181, "0800000000000000", 8, 0, CANP_ERR_NOT_PROTOCOL, CANP_RES_INTERNAL},
        {0x601, "0800000000000000", 8, CANP_FRAME_EXT, CANP_ERR_NOT_PROTOCOL, CANP_RES_INTERNAL},
    };
    for (size_t i = 0; i < TEST_COUNT(v); i++) {
        canp_frame f = cmd_bytes(v[i].id, v[i].data);
        f.len = (uint8_t)v[i].len;
        f.flags = v[i].flags;
        canp_command c;
        canp_status st = canp_parse_command(&f, 1, &c);
        CHECK(st == v[i].want, "case %zu (%s len %d): %d, want %d", i, v[i].data, v[i].len, st,
              v[i].want);
        int malformed = st == CANP_ERR_LENGTH || st == CANP_ERR_CMD_UNKNOWN ||
                        st == CANP_ERR_CMD_ARG || st == CANP_ERR_FORMAT;
        CHECK(canp_cmd_is_malformed(st) == malformed, "case %zu counted", i);
        if (st == CANP_OK || malformed) {
            CHECK(canp_result_from_status(st) == v[i].res, "case %zu result", i);
        }
        if (malformed && v[i].len >= 2 && v[i].flags != CANP_FRAME_RTR) {
            CHECK(c.code == f.data[0] && c.token == f.data[1], "case %zu code/token kept", i);
        }
    }
    /* the error codes are distinct */
    const canp_status codes[] = {CANP_ERR_LENGTH, CANP_ERR_CMD_UNKNOWN, CANP_ERR_CMD_ARG,
                                 CANP_ERR_FORMAT, CANP_ERR_OTHER_NODE,  CANP_ERR_NOT_PROTOCOL,
                                 CANP_ERR_ARG};
    for (size_t i = 0; i < TEST_COUNT(codes); i++) {
        for (size_t j = i + 1; j < TEST_COUNT(codes); j++) {
            CHECK(codes[i] != codes[j], "codes %zu and %zu equal", i, j);
        }
    }
    canp_frame f = cmd_bytes(0x601, "0800000000000000");
    canp_command c;
    CHECK(canp_parse_command(&f, 0, &c) == CANP_ERR_ARG, "own node 0");
    CHECK(canp_parse_command(NULL, 1, &c) == CANP_ERR_ARG, "NULL frame");
    CHECK(canp_parse_command(&f, 1, NULL) == CANP_ERR_ARG, "NULL out");
    /* a flood of random frames: only known results, never anything else */
    long ok = 0, malformed = 0, ignored = 0, other = 0;
    for (int i = 0; i < 200000; i++) {
        canp_frame g;
        memset(&g, 0, sizeof(g));
        g.id = (rng_below(2) == 0) ? 0x600u + rng_below(4) : rng_below(0x800);
        g.len = (uint8_t)(rng_below(3) == 0 ? rng_below(65) : 8);
        g.flags = (uint8_t)(rng_below(10) == 0 ? rng_below(8) : 0);
        for (int k = 0; k < 64; k++) {
            g.data[k] = (uint8_t)(rng_below(3) == 0 ? rng_u64() : 0);
        }
        g.data[0] = (uint8_t)rng_below(12);
        canp_status st = canp_parse_command(&g, 1, &c);
        if (st == CANP_OK) {
            ok++;
        } else if (canp_cmd_is_malformed(st)) {
            malformed++;
        } else if (st == CANP_ERR_OTHER_NODE || st == CANP_ERR_NOT_PROTOCOL) {
            ignored++;
        } else {
            other++;
        }
    }
    CHECK(other == 0 && ok > 0 && malformed > 0 && ignored > 0, "ok %ld bad %ld ign %ld other %ld",
          ok, malformed, ignored, other);
}

static void test_acks_roundtrip(void)
{
    canp_ack id;
    memset(&id, 0, sizeof(id));
    id.code = CANP_CMD_IDENTIFY;
    id.token = 77;
    id.protocol = CANP_PROTOCOL_VERSION;
    id.fw_major = 1;
    id.fw_minor = 2;
    id.fw_patch = 3;
    id.caps = CANP_CAP_JOINT | CANP_CAP_FIXED;
    canp_ack cfg;
    memset(&cfg, 0, sizeof(cfg));
    cfg.code = CANP_CMD_GET_CONFIG;
    cfg.token = 1;
    cfg.seq = 5;
    cfg.mode = 1;
    cfg.path = 1;
    cfg.tare = 1;
    cfg.rate_hz = 200;
    cfg.outputs = CANP_OUT_JOINT | CANP_OUT_QUAT;
    canp_ack err;
    memset(&err, 0, sizeof(err));
    err.code = 0x42;
    err.token = 9;
    err.result = CANP_RES_UNKNOWN;
    const canp_ack *all[] = {&id, &cfg, &err};
    for (size_t i = 0; i < TEST_COUNT(all); i++) {
        canp_frame f;
        canp_msg m;
        CHECK(canp_encode_ack(all[i], 17, &f) == CANP_OK && f.id == 0x580u + 17, "encode %zu", i);
        const canp_ack *a = &m.u.ack, *b = all[i];
        CHECK(canp_decode(&f, &m) == CANP_OK && m.kind == CANP_KIND_ACK && m.node_id == 17 &&
                  a->code == b->code && a->token == b->token && a->result == b->result &&
                  a->protocol == b->protocol && a->fw_major == b->fw_major &&
                  a->fw_minor == b->fw_minor && a->fw_patch == b->fw_patch && a->caps == b->caps &&
                  a->seq == b->seq && a->mode == b->mode && a->path == b->path &&
                  a->tare == b->tare && a->outputs == b->outputs && a->rate_hz == b->rate_hz,
              "ack %zu", i);
    }
    /* data bytes are zero unless the command succeeded */
    canp_ack fail = id;
    fail.result = CANP_RES_NOT_READY;
    canp_frame f;
    canp_encode_ack(&fail, 1, &f);
    CHECK(f.data[3] == 0 && f.data[7] == 0, "no data on failure");
}

/* ---- the DBC ---- */

typedef struct {
    const char *name;
    double value;
    double tol;
} expect_sig;

/* Decodes f through the DBC and compares every present signal with want[] (and the sets). */
static void check_dbc_decode(const dbc_db *db, const canp_frame *f, const expect_sig *want,
                             int n_want, const char *what)
{
    const dbc_message *m = dbc_find(db, f->id);
    CHECK(m != NULL, "%s: id 0x%x not in the DBC", what, f->id);
    if (m == NULL) {
        return;
    }
    CHECK(m->dlc == f->len, "%s: DLC %d vs %d", what, m->dlc, f->len);
    int matched = 0;
    for (int i = 0; i < m->n_sig; i++) {
        const dbc_signal *s = &m->sig[i];
        if (!dbc_signal_active(m, s, f->data, f->len)) {
            continue;
        }
        double v;
        CHECK(dbc_phys(s, f->data, f->len, &v) == 0, "%s: %s outside the payload", what, s->name);
        int found = 0;
        for (int k = 0; k < n_want; k++) {
            if (strcmp(want[k].name, s->name) == 0) {
                found = 1;
                matched++;
                CHECK(fabs(v - want[k].value) <= want[k].tol, "%s: %s = %.9g, want %.9g", what,
                      s->name, v, want[k].value);
            }
        }
        CHECK(found, "%s: DBC signal %s not produced by the encoder", what, s->name);
    }
    CHECK(matched == n_want, "%s: %d of %d encoder fields found in the DBC", what, matched, n_want);
}

static int load_dbc(dbc_db *db)
{
    char err[256];
    if (dbc_load(DBC_PATH, db, err, sizeof(err)) != 0) {
        CHECK(0, "cannot read %s: %s", DBC_PATH, err);
        return -1;
    }
    return 0;
}

#define EXACT 1e-9
#define E(n, v)                                                                                    \
    {                                                                                              \
        n, (double)(v), EXACT                                                                      \
    }

static void test_dbc_reader_on_a_hand_made_file(void)
{
    /* a hand-computed example covering both byte orders, sign, scaling and multiplexing */
    const char *text = "VERSION \"\"\n"
                       "BO_ 291 Test: 8 ECU\n"
                       " SG_ Sel M : 0|4@1+ (1,0) [0|15] \"\" RX\n"
                       " SG_ IntelS m1 : 8|12@1- (0.5,-10) [-1034|1013.5] \"V\" RX\n"
                       " SG_ Moto m2 : 7|12@0+ (1,0) [0|4095] \"\" RX\n"
                       " SG_ MotoS : 39|16@0- (1,0) [-32768|32767] \"\" RX\n"
                       " SG_ Bit : 63|1@1+ (1,0) [0|1] \"\" RX\n"
                       "CM_ SG_ 291 Sel \"a comment\n spanning lines; with a semicolon\";\n"
                       "VAL_ 291 Sel 1 \"one\" 2 \"two\" ;\n";
    dbc_db db;
    char err[128];
    CHECK(dbc_parse(text, &db, err, sizeof(err)) == 0, "parse: %s", err);
    const dbc_message *m = dbc_find(&db, 291);
    CHECK(m != NULL && m->n_sig == 5 && m->dlc == 8, "message");
    if (m == NULL || m->n_sig != 5) {
        dbc_free(&db);
        return;
    }
    CHECK(m->sig[0].has_comment && m->sig[0].n_values == 2, "CM_ and VAL_");
    /* bytes: 0x21 (Sel 1, high nibble 2), 0xFE 0x0F: IntelS raw = 0xFFE (12 bits) = -2 ->
       -2 * 0.5 - 10 = -11.  Moto (start 7, MSB of byte 0): bits 7..0 of byte 0 then 7..4 of
       byte 1 = 0x21F = 543.  MotoS start 39 = byte 4 bit 7: bytes 4,5 big-endian 0x8001 =
       -32767.  Bit 63 = byte 7 bit 7. */
    uint8_t d[8] = {0x21, 0xFE, 0x0F, 0x00, 0x80, 0x01, 0x00, 0x80};
    double v;
    dbc_phys(&m->sig[1], d, 8, &v);
    CHECK(v == -11.0, "IntelS %g", v);
    dbc_phys(&m->sig[2], d, 8, &v);
    CHECK(v == 543.0, "Moto %g", v);
    dbc_phys(&m->sig[3], d, 8, &v);
    CHECK(v == -32767.0, "MotoS %g", v);
    dbc_phys(&m->sig[4], d, 8, &v);
    CHECK(v == 1.0, "Bit %g", v);
    CHECK(dbc_signal_active(m, &m->sig[1], d, 8) && !dbc_signal_active(m, &m->sig[2], d, 8),
          "mux selects m1");
    int64_t raw;
    CHECK(dbc_raw(&m->sig[4], d, 7, &raw) == -1, "signal beyond a short payload");
    dbc_free(&db);
    /* malformed input is reported with its line */
    CHECK(dbc_parse("BO_ 1 A: 8 X\n SG_ S : 0|8@2+ (1,0) [0|1] \"\" X\n", &db, err, sizeof(err)) ==
                  -1 &&
              strstr(err, "line 2") != NULL,
          "bad byte order: %s", err);
    CHECK(dbc_parse(" SG_ S : 0|8@1+ (1,0) [0|1] \"\" X\n", &db, err, sizeof(err)) == -1,
          "SG_ outside BO_");
    CHECK(dbc_parse("BO_ 1 A: 8 X\nBO_ 1 B: 8 X\n", &db, err, sizeof(err)) == -1, "duplicate id");
    CHECK(dbc_parse("BO_ 1 A: 8 X\nCM_ SG_ 1 Nope \"x\";\n", &db, err, sizeof(err)) == -1,
          "comment of unknown signal");
    CHECK(dbc_parse("BO_ 1 A: 8 X\nVAL_ 1 S 0 \"a\"\n", &db, err, sizeof(err)) == -1,
          "VAL_ without ';'");
    CHECK(dbc_load("no/such/file.dbc", &db, err, sizeof(err)) == -1, "missing file");
}

static const char *const enum_signals[] = {
    "Lock",       "Alt",       "Invalid", "Largest",  "Page",     "State", "OutAngles",
    "OutQuat",    "OutJoint",  "Seq",     "Mode",     "Path",     "Tare",  "Code",
    "TareAction", "ResetKind", "Result",  "CapJoint", "CapFixed", "CapFD", "StoreMagic"};

static void test_dbc_is_complete_and_documented(void)
{
    dbc_db db;
    if (load_dbc(&db) != 0) {
        return;
    }
    int undocumented = 0, no_values = 0;
    for (int i = 0; i < db.n_msg; i++) {
        const dbc_message *m = &db.msg[i];
        undocumented += !m->has_comment;
        for (int k = 0; k < m->n_sig; k++) {
            const dbc_signal *s = &m->sig[k];
            undocumented += !s->has_comment;
            for (size_t e = 0; e < TEST_COUNT(enum_signals); e++) {
                if (strcmp(s->name, enum_signals[e]) == 0 && s->n_values == 0) {
                    no_values++;
                    CHECK(0, "%s.%s has no VAL_ table", m->name, s->name);
                }
            }
            if (strcmp(s->name, "Phi") == 0 || strcmp(s->name, "Theta") == 0 ||
                strcmp(s->name, "Psi") == 0) {
                CHECK(strcmp(s->unit, "deg") == 0 && s->factor == 0.01, "%s.%s unit/scale", m->name,
                      s->name);
            }
            if (strcmp(s->name, "RateHz") == 0) {
                CHECK(strcmp(s->unit, "Hz") == 0, "%s.RateHz unit", m->name);
            }
            CHECK(s->intel, "%s.%s: the protocol is little-endian", m->name, s->name);
        }
    }
    CHECK(undocumented == 0, "%d messages/signals without CM_", undocumented);
    CHECK(no_values == 0, "%d enum signals without VAL_", no_values);
    test_figure("dbc", "%d messages (nodes 1..%d + broadcast)", db.n_msg, DBC_NODES);
    dbc_free(&db);
}

static void test_dbc_and_encoder_list_the_same_messages(void)
{
    dbc_db db;
    if (load_dbc(&db) != 0) {
        return;
    }
    /* every frame the encoder makes for nodes 1..8 is in the DBC, with length 8 */
    int expected = 0;
    for (int n = 1; n <= DBC_NODES; n++) {
        for (int k = 0; k < (int)CANP_KIND_COUNT; k++) {
            uint32_t id = canp_id((canp_kind)k, (uint8_t)n);
            const dbc_message *m = dbc_find(&db, id);
            CHECK(m != NULL && m->dlc == CANP_DLC, "0x%03x missing or wrong length", id);
            expected++;
        }
    }
    const dbc_message *bc = dbc_find(&db, canp_id(CANP_KIND_CMD, CANP_NODE_BROADCAST));
    CHECK(bc != NULL && bc->dlc == 8, "broadcast command");
    expected++;
    /* and vice versa: every DBC message is a frame of the protocol */
    for (int i = 0; i < db.n_msg; i++) {
        canp_kind kind;
        uint8_t node;
        CHECK(!db.msg[i].extended && canp_id_parse(db.msg[i].id, 0, &kind, &node) == CANP_OK &&
                  node <= DBC_NODES && db.msg[i].dlc == CANP_DLC,
              "DBC message %s (0x%x) is not a frame of the encoder", db.msg[i].name, db.msg[i].id);
    }
    CHECK(db.n_msg == expected, "DBC has %d messages, encoder %d", db.n_msg, expected);
    dbc_free(&db);
}

static double angle_phys(int32_t v, uint8_t invalid)
{
    return invalid ? -327.68 : (double)ref_wrap(v) * 0.01;
}

/* The DBC signals expected of a QUAT frame encoded from q (any scale): the components
 * named by the DBC compared with the normalised input; returns their number. */
static int quat_expect(const canp_frame *f, const double q[4], uint8_t alive, uint8_t invalid,
                       expect_sig *w)
{
    static const char *const comp_name[4][4] = {{NULL, "X_Wmax", "Y_Wmax", "Z_Wmax"},
                                                {"W_Xmax", NULL, "Y_Xmax", "Z_Xmax"},
                                                {"W_Ymax", "X_Ymax", NULL, "Z_Ymax"},
                                                {"W_Zmax", "X_Zmax", "Y_Zmax", NULL}};
    int big = 0;
    for (int k = 1; k < 4; k++) {
        if (fabs(q[k]) > fabs(q[big])) {
            big = k;
        }
    }
    const double sign = q[big] < 0 ? -1.0 : 1.0;
    double qn = 0;
    for (int k = 0; k < 4; k++) {
        qn += q[k] * q[k];
    }
    qn = sqrt(qn);
    int n = 0;
    w[n++] = (expect_sig)E("CRC", ref_p01_crc((uint16_t)f->id, f->data));
    w[n++] = (expect_sig)E("Alive", alive);
    w[n++] = (expect_sig)E("Invalid", invalid);
    if (invalid) {
        w[n++] = (expect_sig)E("Largest", 0);
        for (int k = 1; k < 4; k++) {
            w[n++] = (expect_sig)E(comp_name[0][k], -1.0);
        }
    } else {
        w[n++] = (expect_sig)E("Largest", big);
        for (int k = 0; k < 4; k++) {
            if (k != big) {
                /* rounding to 2^-15 plus float normalisation */
                w[n++] = (expect_sig){comp_name[big][k], sign * q[k] / qn, 0x1p-16 + 1e-6};
            }
        }
    }
    return n;
}

static void test_dbc_decodes_every_encoded_frame(void)
{
    dbc_db db;
    if (load_dbc(&db) != 0) {
        return;
    }
    int frames = 0;
    for (int iter = 0; iter < 3000; iter++) {
        uint8_t node = (uint8_t)(1 + iter % DBC_NODES);
        canp_frame f;
        expect_sig w[24];
        int n = 0;
        /* ANGLES and JOINT */
        canp_angles a = random_angles();
        for (int joint = 0; joint < 2; joint++) {
            joint ? canp_encode_joint(&a, node, &f) : canp_encode_angles(&a, node, &f);
            n = 0;
            w[n++] = (expect_sig)E("CRC", ref_p01_crc((uint16_t)f.id, f.data));
            w[n++] = (expect_sig)E("Alive", a.alive);
            w[n++] = (expect_sig)E("Lock", a.lock);
            w[n++] = (expect_sig)E("Alt", a.alt);
            w[n++] = (expect_sig)E("Invalid", a.invalid);
            w[n++] = (expect_sig)E("Phi", angle_phys(a.phi_cdeg, a.invalid));
            w[n++] = (expect_sig)E("Theta", angle_phys(a.theta_cdeg, a.invalid));
            w[n++] = (expect_sig)E("Psi", angle_phys(a.psi_cdeg, a.invalid));
            check_dbc_decode(&db, &f, w, n, joint ? "JOINT" : "ANGLES");
            frames++;
        }
        /* QUAT: the DBC names the components; compare with the normalised input */
        canp_quat q;
        memset(&q, 0, sizeof(q));
        double g[4], nn = 0;
        for (int k = 0; k < 4; k++) {
            g[k] = rng_gauss();
            nn += g[k] * g[k];
        }
        for (int k = 0; k < 4; k++) {
            q.q[k] = (float)(g[k] / sqrt(nn));
        }
        q.alive = (uint8_t)rng_below(15);
        q.invalid = (uint8_t)(iter % 11 == 0);
        canp_encode_quat(&q, node, &f);
        const double qf[4] = {q.q[0], q.q[1], q.q[2], q.q[3]};
        n = quat_expect(&f, qf, q.alive, q.invalid, w);
        check_dbc_decode(&db, &f, w, n, "QUAT");
        frames++;
        /* the integer encoder (the fixed-point path, the fixed-only node): the same
         * quaternion in Q30 */
        int32_t qi[4];
        for (int k = 0; k < 4; k++) {
            qi[k] = (int32_t)lrint(g[k] / sqrt(nn) * 0x1p30);
        }
        canp_encode_quat_i32(qi, q.invalid, q.alive, node, &f);
        const double qid[4] = {qi[0], qi[1], qi[2], qi[3]};
        n = quat_expect(&f, qid, q.alive, q.invalid, w);
        check_dbc_decode(&db, &f, w, n, "QUAT (integer encoder)");
        frames++;
        /* STATUS, every page */
        for (uint8_t page = 0; page < 3; page++) {
            canp_status_msg s = random_status(page);
            canp_encode_status(&s, node, &f);
            n = 0;
            w[n++] = (expect_sig)E("CRC", ref_p01_crc((uint16_t)f.id, f.data));
            w[n++] = (expect_sig)E("Alive", s.alive);
            w[n++] = (expect_sig)E("Page", page);
            if (page == 0) {
                w[n++] = (expect_sig)E("State", s.state);
                w[n++] = (expect_sig)E("OutAngles", (s.outputs & CANP_OUT_ANGLES) != 0);
                w[n++] = (expect_sig)E("OutQuat", (s.outputs & CANP_OUT_QUAT) != 0);
                w[n++] = (expect_sig)E("OutJoint", (s.outputs & CANP_OUT_JOINT) != 0);
                w[n++] = (expect_sig)E("Seq", s.seq);
                w[n++] = (expect_sig)E("Mode", s.mode);
                w[n++] = (expect_sig)E("Path", s.path);
                w[n++] = (expect_sig)E("Tare", s.tare);
                w[n++] = (expect_sig)E("RateHz", s.rate_hz);
                static const char *const part[4] = {"Mag", "Acc", "Gyr", "Sys"};
                static char names[8][16];
                for (int sen = 0; sen < 2; sen++) {
                    for (int p = 0; p < 4; p++) {
                        snprintf(names[sen * 4 + p], sizeof(names[0]), "Calib%d%s", sen, part[p]);
                        /* BNO055 CALIB_STAT: mag 1:0, acc 3:2, gyr 5:4, sys 7:6 */
                        w[n++] = (expect_sig)E(names[sen * 4 + p], (s.calib[sen] >> (2 * p)) & 3);
                    }
                }
            } else if (page == 1) {
                w[n++] = (expect_sig)E("Sample", s.sample);
                w[n++] = (expect_sig)E("TimeUs", s.time_us);
            } else {
                w[n++] = (expect_sig)E("SensorErrors", s.sensor_errors);
                w[n++] = (expect_sig)E("TxErrors", s.tx_errors);
                w[n++] = (expect_sig)E("BadCommands", s.bad_commands);
            }
            check_dbc_decode(&db, &f, w, n, "STATUS");
            frames++;
        }
        /* CMD, every command, to this node and broadcast */
        canp_command c;
        memset(&c, 0, sizeof(c));
        c.code = (uint8_t)(1 + iter % 9);
        c.token = (uint8_t)rng_u64();
        c.action = (uint8_t)rng_below(2);
        c.seq = (uint8_t)rng_below(12);
        c.rate_hz = (uint16_t)(1 + rng_below(1000));
        c.mode = (uint8_t)rng_below(2);
        c.path = (uint8_t)rng_below(2);
        c.outputs = (uint8_t)rng_below(8);
        c.kind = (uint8_t)rng_below(3);
        uint8_t target = (iter % 5 == 0) ? 0 : node;
        canp_encode_command(&c, target, &f);
        n = 0;
        w[n++] = (expect_sig)E("Code", c.code);
        w[n++] = (expect_sig)E("Token", c.token);
        switch (c.code) {
        case CANP_CMD_TARE:
            w[n++] = (expect_sig)E("TareAction", c.action);
            break;
        case CANP_CMD_SET_SEQ:
            w[n++] = (expect_sig)E("Seq", c.seq);
            break;
        case CANP_CMD_SET_RATE:
            w[n++] = (expect_sig)E("RateHz", c.rate_hz);
            break;
        case CANP_CMD_SET_MODE:
            w[n++] = (expect_sig)E("Mode", c.mode);
            w[n++] = (expect_sig)E("Path", c.path);
            break;
        case CANP_CMD_SET_OUTPUT:
            w[n++] = (expect_sig)E("OutAngles", (c.outputs & 1) != 0);
            w[n++] = (expect_sig)E("OutQuat", (c.outputs & 2) != 0);
            w[n++] = (expect_sig)E("OutJoint", (c.outputs & 4) != 0);
            break;
        case CANP_CMD_STORE:
            w[n++] = (expect_sig)E("StoreMagic", 0x65766173u);
            break;
        case CANP_CMD_RESET:
            w[n++] = (expect_sig)E("ResetKind", c.kind);
            break;
        default:
            break;
        }
        check_dbc_decode(&db, &f, w, n, "CMD");
        frames++;
        /* ACK: identify, get_config, and an error reply */
        canp_ack k;
        memset(&k, 0, sizeof(k));
        k.token = (uint8_t)rng_u64();
        int variant = iter % 3;
        k.code = (uint8_t)(variant == 0   ? CANP_CMD_IDENTIFY
                           : variant == 1 ? CANP_CMD_GET_CONFIG
                                          : 1 + iter % 7);
        k.result = (uint8_t)(variant == 2 ? rng_below(CANP_RES_COUNT) : 0);
        k.protocol = 1;
        k.fw_major = (uint8_t)rng_u64();
        k.fw_minor = (uint8_t)rng_u64();
        k.fw_patch = (uint8_t)rng_u64();
        k.caps = (uint8_t)rng_below(8);
        k.seq = (uint8_t)rng_below(12);
        k.mode = (uint8_t)rng_below(2);
        k.path = (uint8_t)rng_below(2);
        k.tare = (uint8_t)rng_below(2);
        k.rate_hz = (uint16_t)rng_u64();
        k.outputs = (uint8_t)rng_below(8);
        canp_encode_ack(&k, node, &f);
        n = 0;
        w[n++] = (expect_sig)E("Code", k.code);
        w[n++] = (expect_sig)E("Token", k.token);
        w[n++] = (expect_sig)E("Result", k.result);
        if (variant == 0) {
            w[n++] = (expect_sig)E("Protocol", k.protocol);
            w[n++] = (expect_sig)E("FwMajor", k.fw_major);
            w[n++] = (expect_sig)E("FwMinor", k.fw_minor);
            w[n++] = (expect_sig)E("FwPatch", k.fw_patch);
            w[n++] = (expect_sig)E("CapJoint", (k.caps & 1) != 0);
            w[n++] = (expect_sig)E("CapFixed", (k.caps & 2) != 0);
            w[n++] = (expect_sig)E("CapFD", (k.caps & 4) != 0);
        } else if (variant == 1) {
            w[n++] = (expect_sig)E("Seq", k.seq);
            w[n++] = (expect_sig)E("Mode", k.mode);
            w[n++] = (expect_sig)E("Path", k.path);
            w[n++] = (expect_sig)E("Tare", k.tare);
            w[n++] = (expect_sig)E("RateHz", k.rate_hz);
            w[n++] = (expect_sig)E("OutAngles", (k.outputs & 1) != 0);
            w[n++] = (expect_sig)E("OutQuat", (k.outputs & 2) != 0);
            w[n++] = (expect_sig)E("OutJoint", (k.outputs & 4) != 0);
        }
        check_dbc_decode(&db, &f, w, n, "ACK");
        frames++;
    }
    test_figure("dbc decode", "%d encoder frames decoded through %s", frames, DBC_PATH);
    dbc_free(&db);
}

/* ---- bus load ---- */

/* Classic CAN base frame with s data bytes (Davis, Burns, Bril, Lukkien 2007): g = 34 bits
   subject to stuffing before the data (SOF, 11-bit id, RTR, IDE, r0, DLC, 15-bit CRC),
   13 bits not stuffed (CRC delimiter, ACK slot and delimiter, 7-bit EOF, 3-bit IFS), and
   at most floor((g + 8s - 1) / 4) stuff bits. */
static int frame_bits_nominal(int s)
{
    return 34 + 8 * s + 13;
}
static int frame_bits_worst(int s)
{
    return frame_bits_nominal(s) + (34 + 8 * s - 1) / 4;
}

/* CRC-15/CAN (poly 0x4599, init 0) of a bit string */
static unsigned crc15_bits(const uint8_t *bits, int n)
{
    unsigned crc = 0;
    for (int i = 0; i < n; i++) {
        unsigned top = ((crc >> 14) & 1u) ^ bits[i];
        crc = (crc << 1) & 0x7FFFu;
        if (top) {
            crc ^= 0x4599u;
        }
    }
    return crc;
}

static int count_stuff_bits_impl(const uint8_t *bits, int n);
static int count_stuff_bits(const uint8_t *bits, int n)
{
    return count_stuff_bits_impl(bits, n);
}

/* Stuff bits of a real classic base data frame: built bit by bit, stuffed from SOF to the
   end of the CRC sequence (one opposite bit after five equal ones, counting stuff bits). */
static int frame_stuff_bits(const canp_frame *f)
{
    uint8_t bits[128];
    int n = 0;
    bits[n++] = 0; /* SOF (dominant) */
    for (int i = 10; i >= 0; i--) {
        bits[n++] = (uint8_t)((f->id >> i) & 1u);
    }
    bits[n++] = 0; /* RTR */
    bits[n++] = 0; /* IDE */
    bits[n++] = 0; /* r0 */
    for (int i = 3; i >= 0; i--) {
        bits[n++] = (uint8_t)((f->len >> i) & 1u);
    }
    for (int b = 0; b < f->len; b++) {
        for (int i = 7; i >= 0; i--) {
            bits[n++] = (uint8_t)((f->data[b] >> i) & 1u);
        }
    }
    unsigned crc = crc15_bits(bits, n);
    for (int i = 14; i >= 0; i--) {
        bits[n++] = (uint8_t)((crc >> i) & 1u);
    }
    return count_stuff_bits(bits, n);
}

static int count_stuff_bits_impl(const uint8_t *bits, int n)
{
    int stuff = 0, run = 0;
    uint8_t last = 2;
    for (int i = 0; i < n; i++) {
        if (bits[i] == last) {
            run++;
        } else {
            last = bits[i];
            run = 1;
        }
        if (run == 5) {
            stuff++;
            last = (uint8_t)!last; /* the stuff bit starts a new run */
            run = 1;
        }
    }
    return stuff;
}

static void test_can_frame_length_and_stuffing(void)
{
    /* CRC-15/CAN catalogue check: "123456789" -> 0x059E */
    uint8_t bits[72];
    const char *s = "123456789";
    for (int i = 0; i < 72; i++) {
        bits[i] = (uint8_t)((s[i / 8] >> (7 - i % 8)) & 1);
    }
    CHECK(crc15_bits(bits, 72) == 0x059E, "CRC-15 check 0x%04x", crc15_bits(bits, 72));
    CHECK(frame_bits_nominal(8) == 111 && frame_bits_worst(8) == 135, "111 / 135 bits");
    CHECK(frame_bits_worst(0) == 47 + 8, "empty frame 55 bits");
    /* all-equal data stuffs heavily: a real frame stays within the bound */
    int worst = 0;
    for (int i = 0; i < 30000; i++) {
        canp_frame f;
        uint8_t node = (uint8_t)(1 + rng_below(127));
        if (i % 3 == 0) {
            canp_angles a = random_angles();
            if (i % 9 == 0) {
                a.phi_cdeg = a.theta_cdeg = a.psi_cdeg = 0; /* long runs of zeros */
            }
            canp_encode_angles(&a, node, &f);
        } else if (i % 3 == 1) {
            canp_status_msg st = random_status((uint8_t)rng_below(3));
            canp_encode_status(&st, node, &f);
        } else {
            canp_command c;
            memset(&c, 0, sizeof(c));
            c.code = CANP_CMD_IDENTIFY;
            canp_encode_command(&c, node, &f);
        }
        int st = frame_stuff_bits(&f);
        if (st > worst) {
            worst = st;
        }
    }
    CHECK(worst <= (34 + 64 - 1) / 4, "stuff bits %d above the bound 24", worst);
    /* the counter on hand-made bit strings: 5 equal bits take a stuff bit, which starts the
       next run; five equal bits then alternating runs of four reach floor((n - 1) / 4) */
    uint8_t p[98];
    memset(p, 0, 10);
    CHECK(count_stuff_bits(p, 4) == 0 && count_stuff_bits(p, 5) == 1, "00000");
    CHECK(count_stuff_bits(p, 10) == 2, "10 zeros: 2");
    uint8_t q2[10] = {0, 0, 0, 0, 0, 1, 1, 1, 1, 1};
    CHECK(count_stuff_bits(q2, 10) == 2, "0000011111: 2");
    for (int i = 0; i < 98; i++) {
        p[i] = (uint8_t)(i >= 5 && ((i - 5) / 4) % 2 == 0); /* 00000 1111 0000 ... */
    }
    CHECK(count_stuff_bits(p, 98) == (98 - 1) / 4, "worst pattern: %d, bound %d",
          count_stuff_bits(p, 98), (98 - 1) / 4);
    canp_frame z;
    memset(&z, 0, sizeof(z));
    z.len = 8;
    int zs = frame_stuff_bits(&z);
    test_figure("stuffing",
                "max %d stuff bits in 30000 protocol frames (bound 24); all-zero "
                "frame %d",
                worst, zs);
}

/* Bus load in percent: nodes x (rate x frames + status frames/s) x worst-case bits. */
static double busload(int nodes, int rate, int frames, double bitrate)
{
    double per_node = (double)rate * frames + 1000.0 / CANP_STATUS_PERIOD_MS;
    return 100.0 * nodes * per_node * frame_bits_worst(8) / bitrate;
}

static void make_busload_table(char *out, size_t len)
{
    static const int nodes[] = {1, 2, 4, 8};
    static const int rates[] = {50, 100, 200};
    size_t n = 0;
    n += (size_t)snprintf(out + n, len - n,
                          "| nodes | rate (Hz) | 1 frame/sample: 500k | 1M | 2 frames: 500k | "
                          "1M | 3 frames: 500k | 1M |\n"
                          "|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (size_t i = 0; i < TEST_COUNT(nodes); i++) {
        for (size_t r = 0; r < TEST_COUNT(rates); r++) {
            n += (size_t)snprintf(out + n, len - n, "| %d | %d |", nodes[i], rates[r]);
            for (int fr = 1; fr <= 3; fr++) {
                n += (size_t)snprintf(out + n, len - n, " %.1f%% | %.1f%% |",
                                      busload(nodes[i], rates[r], fr, 500e3),
                                      busload(nodes[i], rates[r], fr, 1e6));
            }
            n += (size_t)snprintf(out + n, len - n, "\n");
        }
    }
}

static void test_busload_table_in_protocol_md(void)
{
    char table[4096];
    make_busload_table(table, sizeof(table));
    CHECK(fabs(busload(8, 200, 3, 1e6) - 8 * 610 * 135 / 1e4) < 1e-9, "8 x 200 Hz x 3 check");
    FILE *f = fopen(PROTOCOL_PATH, "r");
    CHECK(f != NULL, "cannot open %s", PROTOCOL_PATH);
    if (f == NULL) {
        return;
    }
    static char doc[65536];
    size_t got = fread(doc, 1, sizeof(doc) - 1, f);
    fclose(f);
    doc[got] = '\0';
    const char *b = strstr(doc, "<!-- busload:begin -->\n");
    const char *e = strstr(doc, "<!-- busload:end -->");
    CHECK(b != NULL && e != NULL && e > b, "busload markers missing");
    if (b == NULL || e == NULL || e <= b) {
        printf("%s", table);
        return;
    }
    b += strlen("<!-- busload:begin -->\n");
    int same = (size_t)(e - b) == strlen(table) && memcmp(b, table, strlen(table)) == 0;
    CHECK(same, "bus-load table in %s differs from the computed one", PROTOCOL_PATH);
    if (!same) {
        printf("computed table:\n%s", table);
    }
    test_figure("busload", "8 nodes x 200 Hz x 2 frames: %.1f%% of 1 Mbit/s, %.1f%% of 500 kbit/s",
                busload(8, 200, 2, 1e6), busload(8, 200, 2, 500e3));
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_crc8_published_check_values),
        TEST(test_crc8_every_state_and_byte),
        TEST(test_e2e_p01_published_examples),
        TEST(test_alive_and_sample_counters_wrap),
        TEST(test_ids_unique_for_all_node_ids),
        TEST(test_angles_roundtrip_and_wrap),
        TEST(test_angles_unwrap_by_nearest),
        TEST(test_cdeg_from_rad_rounds_half_away),
        TEST(test_quat_smallest_three_error_bound),
        TEST(test_quat_q14_integer_encoder),
        TEST(test_rsqrt_q30_bound),
        TEST(test_quat_i32_integer_encoder_exact),
        TEST(test_status_pages_roundtrip),
        TEST(test_decode_rejects_bad_frames),
        TEST(test_encoders_reject_bad_arguments),
        TEST(test_crc_detects_all_single_and_double_bit_errors),
        TEST(test_rx_check_lost_repeated_corrupt),
        TEST(test_commands_roundtrip),
        TEST(test_malformed_commands_rejected_with_distinct_codes),
        TEST(test_acks_roundtrip),
        TEST(test_dbc_reader_on_a_hand_made_file),
        TEST(test_dbc_is_complete_and_documented),
        TEST(test_dbc_and_encoder_list_the_same_messages),
        TEST(test_dbc_decodes_every_encoded_frame),
        TEST(test_can_frame_length_and_stuffing),
        TEST(test_busload_table_in_protocol_md),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
