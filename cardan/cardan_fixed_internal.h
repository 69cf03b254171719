/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_fixed_internal.h
 * @brief Internal to the fixed-point matrix path: its tables and limits, and its AVX2 lanes.
 *
 * Internal: included by cardan_fixed.c (every target) and by
 * cardan_fixed_avx2.c (x86-64 hosts), so that both read one copy of each
 * constant.  Each includer gets its own static copy of the tables.
 */
#ifndef CARDAN_FIXED_INTERNAL_H
#define CARDAN_FIXED_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "cardan_fixed.h"

/*
 * Reciprocals of X in [2^30, 2^31), indexed by k = X / 2^22 - 256 (also the seeds of
 * recip62, for n = 2 X):
 * recip_tab[k] = round(2^46 / Xm), Xm = (k + 1/2) 2^22 + 2^30 the middle of the
 * interval; relative error at most 1/512 (at X = 2^30) before the Newton step.  512 bytes
 * and a zero pad, so that a 32-bit read at entry 255 (AVX2 gathers) stays inside.
 */
static const uint16_t recip_tab[257] = {
    65408u, 65154u, 64902u, 64652u, 64404u, 64158u, 63913u, 63671u, 63430u, 63191u, 62954u, 62719u,
    62485u, 62253u, 62023u, 61795u, 61568u, 61343u, 61119u, 60897u, 60677u, 60458u, 60241u, 60026u,
    59812u, 59599u, 59388u, 59179u, 58971u, 58764u, 58559u, 58356u, 58153u, 57952u, 57753u, 57555u,
    57358u, 57163u, 56968u, 56776u, 56584u, 56394u, 56205u, 56017u, 55831u, 55646u, 55462u, 55279u,
    55098u, 54917u, 54738u, 54560u, 54383u, 54207u, 54033u, 53859u, 53687u, 53516u, 53346u, 53177u,
    53009u, 52842u, 52676u, 52511u, 52347u, 52184u, 52022u, 51862u, 51702u, 51543u, 51385u, 51228u,
    51072u, 50917u, 50763u, 50610u, 50458u, 50306u, 50156u, 50007u, 49858u, 49710u, 49563u, 49417u,
    49272u, 49128u, 48985u, 48842u, 48700u, 48559u, 48419u, 48280u, 48141u, 48003u, 47867u, 47730u,
    47595u, 47460u, 47326u, 47193u, 47061u, 46929u, 46798u, 46668u, 46539u, 46410u, 46282u, 46155u,
    46028u, 45902u, 45777u, 45652u, 45528u, 45405u, 45283u, 45161u, 45040u, 44919u, 44799u, 44680u,
    44561u, 44443u, 44326u, 44209u, 44093u, 43977u, 43862u, 43748u, 43634u, 43521u, 43408u, 43296u,
    43185u, 43074u, 42963u, 42854u, 42744u, 42636u, 42528u, 42420u, 42313u, 42207u, 42101u, 41996u,
    41891u, 41786u, 41683u, 41579u, 41476u, 41374u, 41272u, 41171u, 41070u, 40970u, 40870u, 40771u,
    40672u, 40574u, 40476u, 40378u, 40281u, 40185u, 40089u, 39993u, 39898u, 39804u, 39709u, 39616u,
    39522u, 39429u, 39337u, 39245u, 39153u, 39062u, 38971u, 38881u, 38791u, 38702u, 38613u, 38524u,
    38436u, 38348u, 38260u, 38173u, 38087u, 38000u, 37915u, 37829u, 37744u, 37659u, 37575u, 37491u,
    37407u, 37324u, 37241u, 37159u, 37077u, 36995u, 36914u, 36833u, 36752u, 36672u, 36592u, 36512u,
    36433u, 36354u, 36275u, 36197u, 36119u, 36041u, 35964u, 35887u, 35810u, 35734u, 35658u, 35583u,
    35507u, 35432u, 35358u, 35283u, 35209u, 35136u, 35062u, 34989u, 34916u, 34844u, 34771u, 34700u,
    34628u, 34557u, 34486u, 34415u, 34344u, 34274u, 34204u, 34135u, 34065u, 33996u, 33928u, 33859u,
    33791u, 33723u, 33655u, 33588u, 33521u, 33454u, 33387u, 33321u, 33255u, 33189u, 33124u, 33059u,
    32994u, 32929u, 32864u, 32800u, 0u /* pad: 32-bit reads of entry 255 */};

/*
 * First rotation of the octant reduction: atan(k / 32) in 2^-34 turn for
 * k = 0..32 (rounded from a 50-digit reference; 2^31 is pi/4).  132 bytes.
 */
static const uint32_t atan_tab[33] = {
    0u,          85417861u,   170669324u,  255589927u,  340019024u,  423801562u,  506789690u,
    588844181u,  669835629u,  749645397u,  828166314u,  905303124u,  980972688u,  1055103973u,
    1127637829u, 1198526605u, 1267733622u, 1335232527u, 1401006571u, 1465047826u, 1527356380u,
    1587939507u, 1646810863u, 1703989687u, 1759500051u, 1813370146u, 1865631615u, 1916318946u,
    1965468907u, 2013120049u, 2059312252u, 2104086323u, 2147483648u};

/*
 * 2^36 / sqrt(1024 + k^2) = 2^31 * 32 / |(32, k)| for k = 0..32, rounded: the
 * length lost by the pseudo-rotation (32, k).  132 bytes.
 */
static const uint32_t inv_len_tab[33] = {
    2147483648u, 2146435839u, 2143301592u, 2138108220u, 2130900515u, 2121739687u, 2110701950u,
    2097876813u, 2083365155u, 2067277153u, 2049730145u, 2030846508u, 2010751598u, 1989571825u,
    1967432896u, 1944458259u, 1920767767u, 1896476567u, 1871694214u, 1846524002u, 1821062491u,
    1795399217u, 1769616557u, 1743789732u, 1717986918u, 1692269457u, 1666692124u, 1641303463u,
    1616146146u, 1591257362u, 1566669216u, 1542409134u, 1518500250u};

/*
 * 2^39 / (2 pi sqrt(1024 + k^2)) for k = 0..32, rounded: the sine of the
 * residual angle of a vector of known length, in 2^-34 turn.  132 bytes.
 */
static const uint32_t sin_turn_tab[33] = {
    2734261102u, 2732926991u, 2728936343u, 2722323936u, 2713146801u, 2701482872u, 2687429189u,
    2671099718u, 2652622902u, 2632139021u, 2609797477u, 2585754083u, 2560168449u, 2533201524u,
    2505013364u, 2475761148u, 2445597477u, 2414668961u, 2383115089u, 2351067380u, 2318648777u,
    2285973282u, 2253145780u, 2220262044u, 2187408882u, 2154664393u, 2122098321u, 2089772474u,
    2057741183u, 2026051799u, 1994745200u, 1963856303u, 1933414567u};

/* Largest element accepted: 1 + tol in Q30. */
#define ELEM_MAX ((int32_t)(CARDAN_Q30_ONE + CARDAN_ROT_TOL_Q))
/* Deviations (Q30 LSB) below which the matrix is used as it is, and the Newton-Schulz target. */
#define DEV_SKIP 16u
#define DEV_DONE 12u

/*
 * |sin theta| (Cardanian) or |cos theta| (Eulerian) up to which psi is taken
 * directly from its own vector, whose length is then small >= 0.2508
 * (0.968 2^30): the combination is phi + sigma psi.  Beyond it (near the
 * lock) the combination comes from its well-conditioned vector and psi =
 * sigma (combo - phi).
 */
#define FAST_MAX 1039382086u

/* cardan_angles_from_matrices_q30 as a loop over the single call (arguments checked by the
 * caller): the entry on targets and CPUs without AVX2. */
cardan_status cardan_angles_from_matrices_q30_loop(cardan_seq seq, size_t n, const int32_t *t,
                                                   cardan_angles_q *out, cardan_angles_q *alt,
                                                   cardan_status *st);

/*
 * cardan_angles_from_matrices_q30 in 24 AVX2 lanes (cardan_fixed_avx2.c,
 * x86-64): the same arguments (checked by the caller) and results bit for bit;
 * the matrices its lanes leave (not a rotation to DEV_SKIP as it is, or an
 * atan2 vector on an octant edge) go to cardan_angles_from_matrix_q30.  With
 * an MXCSR rounding mode other than to nearest, or the inexact exception
 * unmasked, the whole call is cardan_angles_from_matrices_q30_loop.
 */
cardan_status cardan_angles_from_matrices_q30_avx2(cardan_seq seq, size_t n, const int32_t *t,
                                                   cardan_angles_q *out, cardan_angles_q *alt,
                                                   cardan_status *st);

/* The AVX2 lanes' recip_tab entries 0..255, computed as the lanes compute them (for
 * host_tests/test_fixed.c, on CPUs with AVX2, under round to nearest). */
void cardan_fixed_avx2_test_seeds(uint32_t seed[256]);

#endif
