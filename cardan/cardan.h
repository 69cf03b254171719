/* SPDX-License-Identifier: MIT */
/**
 * @file cardan.h
 * @brief Orientation angles (Eulerian/Cardanian) in double and float.
 *
 * Convention (binding, see docs/conventions.md): passive matrices.  The
 * sequence IJK rotates about I by phi, then about the new J by theta, then
 * about the newest K by psi, and T_B/A = R_K(psi) R_J(theta) R_I(phi), so
 * v_B = T v_A and the rows of T are B's unit axes written in A.  Matrices are
 * row-major: t[0] = t11, t[1] = t12, ..., t[8] = t33.  Angles are radians.
 *
 * Canonical ranges: phi, psi in (-pi, pi] (-pi is returned as +pi); theta in
 * [-pi/2, pi/2] for Cardanian sequences and [0, pi] for Eulerian ones.
 *
 * Every function exists twice from one implementation (cardan_impl.inc):
 * `double` without suffix and `float` with the suffix `_f`.  The float
 * variants use single-precision arithmetic only (no double, no libm call
 * when built with -fno-math-errno: sqrtf becomes an instruction).
 *
 * Pure computation: no I/O, no heap, no global mutable state.
 */
#ifndef CARDAN_CARDAN_H
#define CARDAN_CARDAN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Rotation sequences, named by their axes in the order applied. */
typedef enum {
    CARDAN_XYZ = 0, /* Cardanian (three different axes) */
    CARDAN_XZY,
    CARDAN_YXZ,
    CARDAN_YZX,
    CARDAN_ZXY,
    CARDAN_ZYX,
    CARDAN_XYX, /* Eulerian (first axis repeated) */
    CARDAN_XZX,
    CARDAN_YXY,
    CARDAN_YZY,
    CARDAN_ZXZ,
    CARDAN_ZYZ,
    CARDAN_SEQ_COUNT
} cardan_seq;

/** Status codes: 0 on success, negative on error. */
typedef enum {
    CARDAN_OK = 0,
    CARDAN_ERR_ARG = -1,          /* NULL pointer, unknown sequence or axis */
    CARDAN_ERR_NONFINITE = -2,    /* an input is NaN or infinite */
    CARDAN_ERR_NOT_ROTATION = -3, /* matrix off orthonormal/det=+1 by more than CARDAN_ROT_TOL */
    CARDAN_ERR_SINGULAR = -4,     /* angle rates requested at gimbal lock */
    CARDAN_ERR_DEGENERATE = -5,   /* zero quaternion, coincident or collinear markers */
} cardan_status;

/** Gimbal-lock flag: which combination of phi and psi is determined. */
typedef enum {
    CARDAN_LOCK_NONE = 0, /* all three angles determined */
    CARDAN_LOCK_SUM = 1,  /* only phi + psi is determined */
    CARDAN_LOCK_DIFF = 2, /* only phi - psi is determined */
} cardan_lock;

/** Axes, for marker frames: the seed names X transverse, Y antero-posterior, Z longitudinal. */
typedef enum { CARDAN_AXIS_X = 0, CARDAN_AXIS_Y = 1, CARDAN_AXIS_Z = 2 } cardan_axis;

/** Frame in which an angular velocity is expressed. */
typedef enum {
    CARDAN_FRAME_BODY = 0,      /* components in B (the moving frame, rows of T) */
    CARDAN_FRAME_REFERENCE = 1, /* components in A (the reference frame) */
} cardan_frame;

/**
 * Gimbal lock threshold: a matrix is reported locked when |cos theta|
 * (Cardanian) or |sin theta| (Eulerian) is at most this value.  There phi and
 * psi on their own carry an error of about eps/|cos theta| (one half of their
 * digits lost at this threshold) while theta and the combination stay exact.
 */
#define CARDAN_LOCK_THRESHOLD   0x1p-26  /* double: 1.49e-8 */
#define CARDAN_LOCK_THRESHOLD_F 0x1p-12f /* float: 2.44e-4 */

/**
 * Rotation tolerance: the largest deviation accepted in |r1|^2 - 1,
 * |r2|^2 - 1, r1.r2 and r1 x r2 - r3 (r = rows of T).  Beyond it the matrix is
 * CARDAN_ERR_NOT_ROTATION; within it, a matrix that is not orthonormal to
 * working precision is replaced by its nearest rotation (orthogonal polar
 * factor, Newton-Schulz) before the angles are taken.
 */
#define CARDAN_ROT_TOL   1e-3
#define CARDAN_ROT_TOL_F 1e-3f

/**
 * Markers: the angle between origin->axis and origin->plane markers must have
 * |sin| above this, and both distances must be positive, else DEGENERATE.
 */
#define CARDAN_MARKER_SIN_MIN   1e-6
#define CARDAN_MARKER_SIN_MIN_F 1e-4f

/** Angles of one orientation (double).  combo is the determined combination. */
typedef struct {
    double phi;       /* rad, first rotation */
    double theta;     /* rad, second rotation */
    double psi;       /* rad, third rotation */
    double combo;     /* rad in (-pi, pi]: phi+psi (SUM) or phi-psi (DIFF) of the nearest lock */
    cardan_lock lock; /* CARDAN_LOCK_NONE, or which combination alone is determined */
    uint8_t alt;      /* tracker only: 1 when the other solution set is in use */
} cardan_angles;

/** Angles of one orientation (float); members as cardan_angles. */
typedef struct {
    float phi;
    float theta;
    float psi;
    float combo;
    cardan_lock lock;
    uint8_t alt;
} cardan_angles_f;

/**
 * Time-series tracker (caller-owned; all members private).  It picks, sample
 * by sample, the solution set nearest the previous sample, unwraps all three
 * angles (they leave the canonical ranges: a triple somersault reaches 6 pi)
 * and, at the lock, keeps the previous psi and gives the rest to phi.
 */
typedef struct {
    cardan_seq seq;
    uint8_t started;
    double phi, theta, psi; /* rad, unwrapped, of the last sample */
} cardan_tracker;

/** Float tracker; members as cardan_tracker.  Its float history carries about
 * ulp(2 pi N) after N turns (5e-4 rad at 1,000): callers that run for long and need
 * the angles modulo a turn call cardan_tracker_rebase_f after each update. */
typedef struct {
    cardan_seq seq;
    uint8_t started;
    float phi, theta, psi;
} cardan_tracker_f;

/* ---- sequences (type-independent) ---- */

/** Name of a sequence ("XYZ" ...), or NULL for an invalid value.  Static string. */
const char *cardan_seq_name(cardan_seq seq);

/** Parses "XYZ".."ZYZ" (case-insensitive) into *seq.  CARDAN_OK or CARDAN_ERR_ARG. */
cardan_status cardan_seq_parse(const char *name, cardan_seq *seq);

/** 1 for the six Eulerian (repeated-axis) sequences, 0 for Cardanian; -1 if invalid. */
int cardan_seq_is_euler(cardan_seq seq);

/** Axis index (0 = X, 1 = Y, 2 = Z) of rotation n (0..2) of seq, or -1 if invalid. */
int cardan_seq_axis(cardan_seq seq, int n);

/* ---- angles <-> matrix ---- */

/**
 * T = R_K(psi) R_J(theta) R_I(phi) for sequence IJK; any finite angles (rad).
 * Returns CARDAN_OK, CARDAN_ERR_ARG or CARDAN_ERR_NONFINITE (t untouched).
 */
cardan_status cardan_matrix_from_angles(cardan_seq seq, double phi, double theta, double psi,
                                        double t[9]);
/** Float variant of cardan_matrix_from_angles. */
cardan_status cardan_matrix_from_angles_f(cardan_seq seq, float phi, float theta, float psi,
                                          float t[9]);

/**
 * Canonical angles of rotation matrix t into *out and, when alt is not NULL,
 * the other solution set into *alt.  At the lock (see CARDAN_LOCK_THRESHOLD)
 * out->lock says which combination is determined, theta and combo are exact
 * and the split is psi = 0, phi = combo (alt: the other set of that split).
 * Errors: CARDAN_ERR_ARG, CARDAN_ERR_NONFINITE, CARDAN_ERR_NOT_ROTATION; on
 * error *out and *alt are left untouched.  On x86-64 CPUs with AVX2 it runs
 * a four-lane AVX2 object with the same results bit for bit, chosen from the
 * CPU features the compiler runtime reads at start-up (so do not call it from
 * code that runs before constructors).
 */
cardan_status cardan_angles_from_matrix(cardan_seq seq, const double t[9], cardan_angles *out,
                                        cardan_angles *alt);
/** Float variant of cardan_angles_from_matrix. */
cardan_status cardan_angles_from_matrix_f(cardan_seq seq, const float t[9], cardan_angles_f *out,
                                          cardan_angles_f *alt);

/**
 * cardan_angles_from_matrix for n matrices: t holds 9 n entries (matrix i at
 * t + 9 i, row-major), out[i] (and alt[i] when alt is not NULL) its angles,
 * bit for bit those of the single call, and st[i] (when st is not NULL) its
 * status.  Several matrices at a time in the SIMD lanes: for time series.
 * Returns CARDAN_ERR_ARG for an invalid seq or NULL t or out (n > 0), else
 * the error of the first matrix that failed, or CARDAN_OK if none did; a
 * failed matrix leaves its out[i] and alt[i] untouched and the rest go on.
 * t must not overlap out, alt or st (results are stored before some
 * matrices of the same block are read).
 */
cardan_status cardan_angles_from_matrices(cardan_seq seq, size_t n, const double *t,
                                          cardan_angles *out, cardan_angles *alt,
                                          cardan_status *st);
/** Float variant of cardan_angles_from_matrices. */
cardan_status cardan_angles_from_matrices_f(cardan_seq seq, size_t n, const float *t,
                                            cardan_angles_f *out, cardan_angles_f *alt,
                                            cardan_status *st);

/* ---- quaternions ---- */

/**
 * Matrix T of unit quaternion q = (w, x, y, z) (Hamilton, scalar first):
 * q describes B relative to A when R(q) = transpose(T_B/A), v_A = q v_B q*.
 * q need not be normalised (it is, exactly to rounding); q and -q give the
 * same T.  CARDAN_ERR_DEGENERATE for a zero q (any other scale, denormals too, is fine).
 */
cardan_status cardan_matrix_from_quat(const double q[4], double t[9]);
/** Float variant of cardan_matrix_from_quat. */
cardan_status cardan_matrix_from_quat_f(const float q[4], float t[9]);

/**
 * Angles of quaternion q (convention of cardan_matrix_from_quat, any non-zero
 * finite scale, q and -q alike) straight from its half angles, without the
 * matrix and its rotation check (a quaternion is always a rotation): the
 * results, lock flag and other set of cardan_angles_from_matrix of its
 * matrix, to within rounding (the lock is decided on the same |cos theta| or
 * |sin theta|, computed from q).  Errors: CARDAN_ERR_ARG, CARDAN_ERR_NONFINITE,
 * CARDAN_ERR_DEGENERATE (zero q); on error *out and *alt are left untouched.
 * Dispatches to AVX2 on x86-64 as cardan_angles_from_matrix does (same bits).
 */
cardan_status cardan_angles_from_quat(cardan_seq seq, const double q[4], cardan_angles *out,
                                      cardan_angles *alt);
/** Float variant of cardan_angles_from_quat. */
cardan_status cardan_angles_from_quat_f(cardan_seq seq, const float q[4], cardan_angles_f *out,
                                        cardan_angles_f *alt);

/**
 * Unit quaternion of rotation matrix t (the inverse of cardan_matrix_from_quat),
 * sign chosen so that w >= 0 (w = 0: first non-zero of x, y, z positive).
 * Same input checks as cardan_angles_from_matrix.
 */
cardan_status cardan_quat_from_matrix(const double t[9], double q[4]);
/** Float variant of cardan_quat_from_matrix. */
cardan_status cardan_quat_from_matrix_f(const float t[9], float q[4]);

/** Normalises q in place to unit length.  CARDAN_ERR_DEGENERATE for a zero q. */
cardan_status cardan_quat_normalize(double q[4]);
/** Float variant of cardan_quat_normalize. */
cardan_status cardan_quat_normalize_f(float q[4]);

/** Hamilton product r = a * b (r may alias a or b).  Always CARDAN_OK unless NULL. */
cardan_status cardan_quat_multiply(const double a[4], const double b[4], double r[4]);
/** Float variant of cardan_quat_multiply. */
cardan_status cardan_quat_multiply_f(const float a[4], const float b[4], float r[4]);

/* ---- joints ---- */

/**
 * Relative orientation of distal D to proximal P: t_dp = t_dg * transpose(t_pg),
 * both given relative to the global frame.  t_dp must not alias the inputs.
 * Input checks as cardan_angles_from_matrix.
 */
cardan_status cardan_joint_matrix(const double t_pg[9], const double t_dg[9], double t_dp[9]);
/** Float variant of cardan_joint_matrix. */
cardan_status cardan_joint_matrix_f(const float t_pg[9], const float t_dg[9], float t_dp[9]);

/** Joint angles of D relative to P from two matrices (see cardan_angles_from_matrix). */
cardan_status cardan_joint_angles(cardan_seq seq, const double t_pg[9], const double t_dg[9],
                                  cardan_angles *out, cardan_angles *alt);
/** Float variant of cardan_joint_angles. */
cardan_status cardan_joint_angles_f(cardan_seq seq, const float t_pg[9], const float t_dg[9],
                                    cardan_angles_f *out, cardan_angles_f *alt);

/**
 * Joint angles from the two segments' quaternions in the global frame
 * (q_dp = conj(q_p) * q_d, then cardan_angles_from_quat).  CARDAN_ERR_DEGENERATE for a
 * zero quaternion.
 */
cardan_status cardan_joint_angles_quat(cardan_seq seq, const double q_p[4], const double q_d[4],
                                       cardan_angles *out, cardan_angles *alt);
/** Float variant of cardan_joint_angles_quat. */
cardan_status cardan_joint_angles_quat_f(cardan_seq seq, const float q_p[4], const float q_d[4],
                                         cardan_angles_f *out, cardan_angles_f *alt);

/* ---- segment frame from markers ---- */

/**
 * Segment frame T (segment relative to global) from three marker positions
 * (global coordinates, any length unit): axis `primary` points from `origin`
 * to `axis_marker`; axis `secondary` lies in the plane of the three markers,
 * on the side of `plane_marker`, orthogonal to the primary (Gram-Schmidt);
 * the third axis completes a right-handed frame.  E.g. the seed's thigh:
 * primary Z (longitudinal, knee to hip), secondary X (transverse).
 * CARDAN_ERR_ARG if primary == secondary; CARDAN_ERR_DEGENERATE for
 * coincident or collinear markers (see CARDAN_MARKER_SIN_MIN).
 */
cardan_status cardan_frame_from_markers(const double origin[3], const double axis_marker[3],
                                        const double plane_marker[3], cardan_axis primary,
                                        cardan_axis secondary, double t[9]);
/** Float variant of cardan_frame_from_markers. */
cardan_status cardan_frame_from_markers_f(const float origin[3], const float axis_marker[3],
                                          const float plane_marker[3], cardan_axis primary,
                                          cardan_axis secondary, float t[9]);

/* ---- angular velocity <-> angle rates ---- */

/**
 * Angular velocity omega (rad/s) of B relative to A, in `frame`, from the
 * angles (rad) and their rates (rad/s) of sequence seq.  Valid everywhere.
 */
cardan_status cardan_omega_from_rates(cardan_seq seq, const double angles[3], const double rates[3],
                                      cardan_frame frame, double omega[3]);
/** Float variant of cardan_omega_from_rates. */
cardan_status cardan_omega_from_rates_f(cardan_seq seq, const float angles[3], const float rates[3],
                                        cardan_frame frame, float omega[3]);

/**
 * Angle rates (rad/s) from the angular velocity omega (rad/s, in `frame`):
 * the inverse of cardan_omega_from_rates.  At the lock (|cos theta| or
 * |sin theta| at most the lock threshold) the map is singular:
 * CARDAN_ERR_SINGULAR, rates untouched.
 */
cardan_status cardan_rates_from_omega(cardan_seq seq, const double angles[3], const double omega[3],
                                      cardan_frame frame, double rates[3]);
/** Float variant of cardan_rates_from_omega. */
cardan_status cardan_rates_from_omega_f(cardan_seq seq, const float angles[3], const float omega[3],
                                        cardan_frame frame, float rates[3]);

/* ---- tracker ---- */

/** Starts a tracker for seq with no history.  CARDAN_ERR_ARG for NULL or a bad seq. */
cardan_status cardan_tracker_init(cardan_tracker *tr, cardan_seq seq);
/** Float variant of cardan_tracker_init. */
cardan_status cardan_tracker_init_f(cardan_tracker_f *tr, cardan_seq seq);

/** Forgets the history: the next sample gives the canonical set again. */
void cardan_tracker_reset(cardan_tracker *tr);
/** Float variant of cardan_tracker_reset. */
void cardan_tracker_reset_f(cardan_tracker_f *tr);

/**
 * Moves the history by whole turns into (-pi, pi]: later outputs continue from
 * there, shifted by the same whole turns.  For callers that need the angles
 * modulo a turn only and run for long (a node's CAN fields): a float history of
 * 1,000 turns has lost 3 digits.  No-op without history.  CARDAN_ERR_ARG for NULL.
 */
cardan_status cardan_tracker_rebase(cardan_tracker *tr);
/** Float variant of cardan_tracker_rebase. */
cardan_status cardan_tracker_rebase_f(cardan_tracker_f *tr);

/**
 * Feeds one sample (matrix t) and writes continuous angles (rad, unwrapped,
 * not limited to the canonical ranges) into *out; out->alt tells which
 * solution set was picked, out->lock the lock flag.  On error (codes as
 * cardan_angles_from_matrix) the history is kept and *out untouched.
 */
cardan_status cardan_tracker_update(cardan_tracker *tr, const double t[9], cardan_angles *out);
/** Float variant of cardan_tracker_update. */
cardan_status cardan_tracker_update_f(cardan_tracker_f *tr, const float t[9], cardan_angles_f *out);

/**
 * Feeds one already-extracted sample (canonical angles with their lock flag,
 * as cardan_angles_from_matrix gives them) to the tracker.  For callers that
 * extract elsewhere (the fixed-point path).  Returns CARDAN_ERR_ARG for NULL.
 */
cardan_status cardan_tracker_update_angles(cardan_tracker *tr, const cardan_angles *canon,
                                           cardan_angles *out);
/** Float variant of cardan_tracker_update_angles. */
cardan_status cardan_tracker_update_angles_f(cardan_tracker_f *tr, const cardan_angles_f *canon,
                                             cardan_angles_f *out);

#ifdef __cplusplus
}
#endif

#endif /* CARDAN_CARDAN_H */
