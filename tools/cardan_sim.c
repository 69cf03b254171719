/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_sim.c
 * @brief cardan-sim: runs the node's own code (libnode.a, the BNO055 driver and source
 *        adapter) on the mock HAL with the BNO055 register model driven by a motion, for one or
 *        more nodes on one simulated bus, and writes the bus traffic as a candump log.
 *
 * Every node runs on its own virtual clock (hal_mock_clock), all starting at 0, so the output
 * depends only on the inputs (the same command line gives a byte-identical log) and a node's
 * frames do not depend on the other nodes: one node's blocking sensor start-up does not delay
 * another's.  The frames of all nodes are merged by time.  The bus is ideal (no arbitration
 * delay, no loss); the nodes do not see each other's frames.
 *
 * Usage: see usage() below.  Exit status: 0 done, 1 input or I/O error, 2 usage error.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef __linux__
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>
#endif

#include "bno055_model.h"
#include "canp.h"
#include "dump_log.h"
#include "hal_mock.h"
#include "node.h"
#include "node_source_bno055.h"
#include "sim_motion.h"

#define SIM_MAX_NODES      8
#define SIM_MAX_DURATION_S 3600.0 /* longest simulated run after the lead, seconds */

typedef struct {
    const sim_motion *motion;
    int sensor;
    uint64_t lead_us;
} sim_cb;

typedef struct {
    /* definition */
    node_config cfg;
    int mode_given;
    int implicit; /* created for options before any --node-id */
    int touched;  /* a node option was given */
    const char *scenario;
    const char *motion_csv;
    const char *bvh;
    const char *bvh_joint;
    sim_motion motion;
    /* runtime: the node's own time line */
    hal_mock_clock clk;
    hal_clock hclk;
    hal_mock_i2c bus;
    hal_i2c hi2c;
    hal_mock_can can;
    hal_can hcan;
    bno055_model model[2];
    sim_cb cb[2];
    node_bno055 src[2];
    node_hw hw;
    node n;
    uint64_t next_us; /* when node_step wants to run next (node's clock) */
    uint32_t spins;   /* steps in a row without progress */
    int done;         /* the node's clock reached the end of the run */
} sim_node;

typedef struct {
    int64_t t_us;
    size_t order;
    canp_frame f;
} sim_frame;

static sim_node nodes[SIM_MAX_NODES];

static void usage(FILE *fp)
{
    fputs("usage: cardan-sim [global options] [node options] [--node-id N [node options]]...\n"
          "Runs the cardan node firmware on simulated hardware (mock HAL, BNO055 model) and\n"
          "writes the CAN traffic as a candump log (canplayer, log2asc, cardan-dump read it).\n"
          "Node options (after --node-id N; the first node is 1 if --node-id is not given):\n"
          "  --node-id N        CAN node id 1..127; starts a new node\n"
          "  --scenario NAME    somersault | gait | shoulder | gimbal (default gait)\n"
          "  --motion FILE.csv  t,qw,qx,qy,qz (one sensor) or t + two quaternions (joint)\n"
          "  --bvh FILE --joint NAME  BVH joint NAME (distal) and its parent (proximal)\n"
          "  --seq SEQ          rotation sequence XYZ..ZYZ (default XYZ)\n"
          "  --rate HZ          output rate 1..400 Hz (default 100)\n"
          "  --mode segment|joint  (default: joint for two-sensor motions)\n"
          "  --fixed            integer (fixed-point) arithmetic path\n"
          "Global options:\n"
          "  --lead S           seconds of simulated time before the motion starts, for the\n"
          "                     sensor to boot (default 2.0)\n"
          "  --duration S       simulated seconds after the lead, 0.001..3600 (default: the\n"
          "                     longest motion, which must then be at most 3600 s)\n"
          "  -o FILE            write the log to FILE (default: standard output)\n"
          "  --iface NAME       interface name in the log (default vcan0)\n"
          "  --can IFACE        send the frames to SocketCAN interface IFACE, in real time\n"
          "  --truth FILE       for validation: one line per node step that sent data frames,\n"
          "                     \"T_US NODE TK0_US TK1_US\": the frames' time and the motion\n"
          "                     times (us, lead included) of the model samples read (-1: none)\n"
          "  -h, --help         this help\n",
          fp);
}

static void motion_cb(void *user, uint64_t t_us, double q[4])
{
    const sim_cb *c = user;
    double t = t_us >= c->lead_us ? (double)(t_us - c->lead_us) * 1e-6 : 0.0;
    sim_motion_eval(c->motion, c->sensor, t, q);
}

static int parse_num(const char *s, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    double v = s != NULL ? strtod(s, &end) : 0.0;
    if (s == NULL || end == s || *end != '\0' || errno != 0 || !(v >= lo && v <= hi)) {
        return -1;
    }
    *out = v;
    return 0;
}

static int frame_cmp(const void *a, const void *b)
{
    const sim_frame *x = a;
    const sim_frame *y = b;
    if (x->t_us != y->t_us) {
        return x->t_us < y->t_us ? -1 : 1;
    }
    return x->order < y->order ? -1 : x->order > y->order ? 1 : 0;
}

#ifdef __linux__
static int send_can(const char *ifname, const sim_frame *fr, size_t n)
{
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0) {
        fprintf(stderr, "cardan-sim: socket: %s\n", strerror(errno));
        return -1;
    }
    int on = 1;
    (void)setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on);
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)if_nametoindex(ifname);
    if (addr.can_ifindex == 0 || bind(s, (struct sockaddr *)&addr, sizeof addr) != 0) {
        fprintf(stderr, "cardan-sim: CAN interface %s: %s\n", ifname,
                addr.can_ifindex == 0 ? "not found" : strerror(errno));
        close(s);
        return -1;
    }
    struct timespec t0;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (size_t i = 0; i < n; i++) {
        struct timespec due = t0;
        int64_t ns = (int64_t)t0.tv_nsec + (fr[i].t_us - fr[0].t_us) * 1000;
        due.tv_sec += (time_t)(ns / 1000000000);
        due.tv_nsec = (long)(ns % 1000000000);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &due, NULL) == EINTR) {
        }
        struct canfd_frame cf;
        memset(&cf, 0, sizeof cf);
        cf.can_id = fr[i].f.id | ((fr[i].f.flags & CANP_FRAME_EXT) ? CAN_EFF_FLAG : 0u);
        cf.len = fr[i].f.len;
        memcpy(cf.data, fr[i].f.data, cf.len);
        size_t mtu = (fr[i].f.flags & CANP_FRAME_FD) ? CANFD_MTU : CAN_MTU;
        if (write(s, &cf, mtu) != (ssize_t)mtu) {
            fprintf(stderr, "cardan-sim: write to %s: %s\n", ifname, strerror(errno));
            close(s);
            return -1;
        }
    }
    close(s);
    return 0;
}
#else
static int send_can(const char *ifname, const sim_frame *fr, size_t n)
{
    (void)fr;
    (void)n;
    fprintf(stderr, "cardan-sim: --can %s: SocketCAN needs Linux\n", ifname);
    return -1;
}
#endif

int main(int argc, char **argv)
{
    const char *out_path = NULL;
    const char *iface = "vcan0";
    const char *can_if = NULL;
    const char *truth_path = NULL;
    double lead_s = 2.0;
    double duration_s = -1.0;
    int nn = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        double d = 0.0;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            usage(stdout);
            return 0;
        }
        if (strcmp(a, "--node-id") == 0 && nn == 1 && nodes[0].implicit && !nodes[0].touched) {
            nn = 0; /* only global options so far: this is the first node */
        }
        if (strcmp(a, "--node-id") == 0 || nn == 0) {
            if (nn == SIM_MAX_NODES) {
                fprintf(stderr, "cardan-sim: at most %d nodes\n", SIM_MAX_NODES);
                return 2;
            }
            sim_node *sn = &nodes[nn++];
            memset(sn, 0, sizeof *sn);
            node_config_default(&sn->cfg, 1);
            sn->implicit = strcmp(a, "--node-id") != 0;
            if (strcmp(a, "--node-id") == 0) {
                if (parse_num(v, 1, 127, &d) != 0 || d != floor(d)) {
                    fprintf(stderr, "cardan-sim: --node-id wants 1..127\n");
                    return 2;
                }
                sn->cfg.node_id = (uint8_t)d;
                for (int k = 0; k < nn - 1; k++) {
                    if (nodes[k].cfg.node_id == sn->cfg.node_id) {
                        fprintf(stderr, "cardan-sim: node id %u given twice\n",
                                (unsigned)sn->cfg.node_id);
                        return 2;
                    }
                }
                i++;
                continue;
            }
        }
        sim_node *sn = &nodes[nn - 1];
        sn->touched |= strcmp(a, "--lead") != 0 && strcmp(a, "--duration") != 0 &&
                       strcmp(a, "-o") != 0 && strcmp(a, "--iface") != 0 && strcmp(a, "--can") != 0;
        if (strcmp(a, "--fixed") == 0) {
            sn->cfg.path = NODE_PATH_FIXED;
        } else if (v == NULL) {
            fprintf(stderr, "cardan-sim: unknown option or missing value: %s\n", a);
            usage(stderr);
            return 2;
        } else if (strcmp(a, "--scenario") == 0) {
            sn->scenario = v;
            i++;
        } else if (strcmp(a, "--motion") == 0) {
            sn->motion_csv = v;
            i++;
        } else if (strcmp(a, "--bvh") == 0) {
            sn->bvh = v;
            i++;
        } else if (strcmp(a, "--joint") == 0) {
            sn->bvh_joint = v;
            i++;
        } else if (strcmp(a, "--seq") == 0) {
            cardan_seq seq;
            if (cardan_seq_parse(v, &seq) != CARDAN_OK) {
                fprintf(stderr, "cardan-sim: --seq %s: want XYZ..ZYZ\n", v);
                return 2;
            }
            sn->cfg.seq = (uint8_t)seq;
            i++;
        } else if (strcmp(a, "--rate") == 0) {
            if (parse_num(v, 1, NODE_BNO055_MAX_RATE_HZ, &d) != 0 || d != floor(d)) {
                fprintf(stderr, "cardan-sim: --rate wants 1..%u\n", NODE_BNO055_MAX_RATE_HZ);
                return 2;
            }
            sn->cfg.rate_hz = (uint16_t)d;
            i++;
        } else if (strcmp(a, "--mode") == 0) {
            if (strcmp(v, "segment") == 0) {
                sn->cfg.mode = NODE_MODE_SEGMENT;
            } else if (strcmp(v, "joint") == 0) {
                sn->cfg.mode = NODE_MODE_JOINT;
            } else {
                fprintf(stderr, "cardan-sim: --mode wants segment or joint\n");
                return 2;
            }
            sn->mode_given = 1;
            i++;
        } else if (strcmp(a, "--lead") == 0) {
            if (parse_num(v, 0.0, 60.0, &lead_s) != 0) {
                fprintf(stderr, "cardan-sim: --lead wants 0..60 s\n");
                return 2;
            }
            i++;
        } else if (strcmp(a, "--duration") == 0) {
            if (parse_num(v, 0.001, SIM_MAX_DURATION_S, &duration_s) != 0) {
                fprintf(stderr, "cardan-sim: --duration wants 0.001..3600 s\n");
                return 2;
            }
            i++;
        } else if (strcmp(a, "-o") == 0) {
            out_path = v;
            i++;
        } else if (strcmp(a, "--iface") == 0) {
            if (strlen(v) == 0 || strlen(v) >= DUMP_IFACE_MAX || strpbrk(v, " \t") != NULL) {
                fprintf(stderr, "cardan-sim: --iface wants 1..15 characters\n");
                return 2;
            }
            iface = v;
            i++;
        } else if (strcmp(a, "--can") == 0) {
            can_if = v;
            i++;
        } else if (strcmp(a, "--truth") == 0) {
            truth_path = v;
            i++;
        } else {
            fprintf(stderr, "cardan-sim: unknown option %s\n", a);
            usage(stderr);
            return 2;
        }
    }
    if (nn == 0) {
        nn = 1;
        node_config_default(&nodes[0].cfg, 1);
    }
    /* motions */
    double longest = 0.0;
    for (int k = 0; k < nn; k++) {
        sim_node *sn = &nodes[k];
        int given = (sn->scenario != NULL) + (sn->motion_csv != NULL) + (sn->bvh != NULL);
        if (given > 1) {
            fprintf(stderr, "cardan-sim: node %u: give one of --scenario, --motion, --bvh\n",
                    (unsigned)sn->cfg.node_id);
            return 2;
        }
        if ((sn->bvh != NULL) != (sn->bvh_joint != NULL)) {
            fprintf(stderr, "cardan-sim: node %u: --bvh and --joint go together\n",
                    (unsigned)sn->cfg.node_id);
            return 2;
        }
        char err[300] = "";
        int rc = 0;
        if (sn->motion_csv != NULL) {
            rc = sim_motion_load_csv(sn->motion_csv, &sn->motion, err, sizeof err);
        } else if (sn->bvh != NULL) {
            rc = sim_motion_load_bvh(sn->bvh, sn->bvh_joint, &sn->motion, err, sizeof err);
        } else if (sim_motion_scenario(sn->scenario != NULL ? sn->scenario : "gait", &sn->motion) !=
                   0) {
            fprintf(stderr,
                    "cardan-sim: unknown scenario %s (somersault, gait, shoulder, gimbal)\n",
                    sn->scenario);
            return 2;
        }
        if (rc != 0) {
            fprintf(stderr, "cardan-sim: %s\n", err);
            return 1;
        }
        if (!sn->mode_given) {
            sn->cfg.mode = sn->motion.natural_joint ? NODE_MODE_JOINT : NODE_MODE_SEGMENT;
        }
        if (sn->cfg.mode == NODE_MODE_JOINT && sn->motion.nsensors < 2) {
            fprintf(stderr, "cardan-sim: node %u: joint mode needs a two-sensor motion\n",
                    (unsigned)sn->cfg.node_id);
            return 2;
        }
        sn->cfg.outputs = node_default_outputs(sn->cfg.mode);
        longest = fmax(longest, sn->motion.duration_s);
    }
    if (duration_s < 0.0) {
        /* the motions' own length, bounded as --duration is (before it becomes microseconds) */
        for (int k = 0; k < nn; k++) {
            const double d = nodes[k].motion.duration_s;
            if (!(d >= 0.0 && d <= SIM_MAX_DURATION_S)) {
                fprintf(stderr,
                        "cardan-sim: node %u: the motion is %.9g s long, more than %.0f s "
                        "(motion times are seconds); give --duration S to simulate its first S "
                        "seconds\n",
                        (unsigned)nodes[k].cfg.node_id, d, SIM_MAX_DURATION_S);
                for (int j = 0; j < nn; j++) {
                    sim_motion_free(&nodes[j].motion);
                }
                return 1;
            }
        }
        duration_s = longest;
    }
    /* hardware: one clock per node, all from 0 */
    const uint64_t lead_us = (uint64_t)llround(lead_s * 1e6);
    const uint64_t end_us = lead_us + (uint64_t)llround(duration_s * 1e6);
    for (int k = 0; k < nn; k++) {
        sim_node *sn = &nodes[k];
        hal_mock_clock_init(&sn->clk, 0, &sn->hclk);
        hal_mock_i2c_init(&sn->bus, &sn->clk, &sn->hi2c);
        hal_mock_can_init(&sn->can, &sn->clk, 1, &sn->hcan);
        sn->hw.clock = sn->hclk;
        sn->hw.can = sn->hcan;
        sn->hw.has_storage = 0;
        sn->hw.nsrc = (uint8_t)(sn->cfg.mode == NODE_MODE_JOINT ? 2 : 1);
        for (uint8_t s = 0; s < sn->hw.nsrc; s++) {
            bno055_config bc = bno055_config_default;
            bc.addr7 = (uint8_t)(0x28 + s);
            sn->cb[s] = (sim_cb){&sn->motion, s, lead_us};
            if (bno055_model_init(&sn->model[s], &sn->bus, bc.addr7, motion_cb, &sn->cb[s]) !=
                    HAL_OK ||
                node_bno055_setup(&sn->src[s], &bc, &sn->hi2c, NULL, &sn->hclk, &sn->hw.src[s]) !=
                    HAL_OK) {
                fprintf(stderr, "cardan-sim: node %u: sensor setup failed\n",
                        (unsigned)sn->cfg.node_id);
                return 1;
            }
        }
        if (node_init(&sn->n, &sn->hw, &sn->cfg, sn->clk.now_us) != NODE_OK) {
            fprintf(stderr, "cardan-sim: node %u: configuration refused (rate, mode?)\n",
                    (unsigned)sn->cfg.node_id);
            return 2;
        }
        sn->next_us = sn->clk.now_us;
    }
    FILE *truth = NULL;
    int terr = 0; /* errno of the truth file's first write error */
    if (truth_path != NULL && (truth = fopen(truth_path, "w")) == NULL) {
        fprintf(stderr, "cardan-sim: %s: %s\n", truth_path, strerror(errno));
        return 1;
    }
    /* run: always step the node that is due first (on its own clock) until every clock has
       reached the end; the order only interleaves the truth lines, the nodes are independent */
    sim_frame *fr = NULL;
    size_t nfr = 0, cap = 0;
    for (;;) {
        int k = -1;
        for (int j = 0; j < nn; j++) {
            if (!nodes[j].done && (k < 0 || nodes[j].next_us < nodes[k].next_us)) {
                k = j;
            }
        }
        if (k < 0) {
            break;
        }
        sim_node *sn = &nodes[k];
        hal_mock_clock *clk = &sn->clk;
        if (sn->next_us > clk->now_us) {
            hal_mock_clock_advance(clk,
                                   (sn->next_us < end_us ? sn->next_us : end_us) - clk->now_us);
        }
        if (clk->now_us >= end_us) {
            sn->done = 1;
            continue;
        }
        uint64_t next = node_step(&sn->n, clk->now_us);
        if (sn->can.tx_total != sn->can.ntx) {
            fprintf(stderr, "cardan-sim: more than %u frames in one step\n",
                    (unsigned)HAL_MOCK_CAN_CAPTURE);
            free(fr);
            return 1;
        }
        if (truth != NULL) {
            for (size_t i = 0; i < sn->can.ntx; i++) {
                canp_kind kind;
                uint8_t id;
                if (canp_id_parse(sn->can.tx[i].id, 0, &kind, &id) == CANP_OK &&
                    (kind == CANP_KIND_ANGLES || kind == CANP_KIND_QUAT ||
                     kind == CANP_KIND_JOINT)) {
                    long long tk[2] = {-1, -1};
                    for (int s = 0; s < sn->hw.nsrc; s++) {
                        if (sn->model[s].snap_has_sample) {
                            tk[s] = (long long)sn->model[s].snap_sample_us;
                        }
                    }
                    errno = 0;
                    if (fprintf(truth, "%llu %u %lld %lld\n",
                                (unsigned long long)sn->can.tx[i].timestamp_us,
                                (unsigned)sn->cfg.node_id, tk[0], tk[1]) < 0 &&
                        terr == 0) {
                        terr = errno != 0 ? errno : EIO;
                    }
                    break;
                }
            }
        }
        for (size_t i = 0; i < sn->can.ntx; i++) {
            if (nfr == cap) {
                cap = cap ? 2 * cap : 4096;
                sim_frame *nf = realloc(fr, cap * sizeof *nf);
                if (nf == NULL) {
                    fprintf(stderr, "cardan-sim: out of memory\n");
                    free(fr);
                    return 1;
                }
                fr = nf;
            }
            const hal_can_frame *h = &sn->can.tx[i];
            sim_frame *o = &fr[nfr];
            memset(o, 0, sizeof *o);
            o->t_us = (int64_t)h->timestamp_us;
            o->order = nfr;
            o->f.id = h->id;
            o->f.flags = (uint8_t)(((h->flags & HAL_CAN_FLAG_EXT) ? CANP_FRAME_EXT : 0u) |
                                   ((h->flags & HAL_CAN_FLAG_FD) ? CANP_FRAME_FD : 0u) |
                                   ((h->flags & HAL_CAN_FLAG_RTR) ? CANP_FRAME_RTR : 0u));
            o->f.len = h->len;
            memcpy(o->f.data, h->data, h->len);
            nfr++;
        }
        hal_mock_can_tx_clear(&sn->can);
        if (next <= sn->next_us && next <= clk->now_us) {
            if (++sn->spins > 100000u) {
                fprintf(stderr, "cardan-sim: node %u makes no progress\n",
                        (unsigned)sn->cfg.node_id);
                free(fr);
                return 1;
            }
        } else {
            sn->spins = 0;
        }
        sn->next_us = next > clk->now_us ? next : clk->now_us + 1;
    }
    if (nfr > 1) {
        qsort(fr, nfr, sizeof *fr, frame_cmp);
    }
    /* each output reports its own error; any of them makes the exit status 1 */
    int rc = 0;
    if (truth != NULL) {
        if (terr == 0 && ferror(truth)) {
            terr = EIO;
        }
        errno = 0;
        if (fclose(truth) != 0 && terr == 0) {
            terr = errno != 0 ? errno : EIO;
        }
        if (terr != 0) {
            fprintf(stderr, "cardan-sim: %s: write error: %s\n", truth_path, strerror(terr));
            rc = 1;
        }
    }
    if (can_if != NULL) {
        if (send_can(can_if, fr, nfr) != 0) {
            rc = 1;
        }
    } else {
        FILE *fp = stdout;
        if (out_path != NULL) {
            fp = fopen(out_path, "w");
            if (fp == NULL) {
                fprintf(stderr, "cardan-sim: %s: %s\n", out_path, strerror(errno));
                free(fr);
                return 1;
            }
        }
        char line[200];
        int lerr = 0; /* errno of the log's first write error */
        for (size_t i = 0; i < nfr && lerr == 0; i++) {
            size_t len = dump_log_format(fr[i].t_us, iface, &fr[i].f, line, sizeof line);
            errno = 0;
            if (len == 0) {
                lerr = EINVAL;
            } else if (fwrite(line, 1, len, fp) != len) {
                lerr = errno != 0 ? errno : EIO;
            }
        }
        errno = 0;
        int closed = 0;
        if (fp != stdout) {
            closed = fclose(fp);
        } else {
            closed = fflush(fp);
        }
        if (closed != 0 && lerr == 0) {
            lerr = errno != 0 ? errno : EIO;
        }
        if (lerr != 0) {
            fprintf(stderr, "cardan-sim: %s: write error: %s\n",
                    out_path != NULL ? out_path : "standard output", strerror(lerr));
            rc = 1;
        }
    }
    free(fr);
    for (int k = 0; k < nn; k++) {
        sim_motion_free(&nodes[k].motion);
    }
    return rc;
}
