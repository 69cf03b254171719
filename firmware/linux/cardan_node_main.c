/* SPDX-License-Identifier: MIT */
/**
 * @file cardan_node_main.c
 * @brief cardan-node: the sensor node on the Linux HAL (SocketCAN, i2c-dev, libgpiod), a thin
 *        loop around node_step() with can-utils style options.
 *
 * Exit status: 0 after a clean shutdown on SIGINT or SIGTERM (or --help); 1 when the CAN
 * interface, the I2C adapter, a GPIO line (--reset-gpio, --drdy-gpio: chip or line) or the
 * state directory cannot be opened, and when the CAN interface is removed while running (a
 * re-plugged adapter is a new interface: the service manager restarts the daemon); 2 for a
 * usage error (unknown option, bad value, a configuration the hardware cannot run).
 */
#include <errno.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bno055.h"
#include "cardan.h"
#include "hal/hal.h"
#include "hal_linux.h"
#include "node.h"
#include "node_source_bno055.h"

static volatile sig_atomic_t stop_requested;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

static void usage(FILE *f, const char *prog)
{
    fprintf(f,
            "Usage: %s [options]\n"
            "Reads BNO055 orientation sensors over I2C and publishes segment and joint angles\n"
            "on a CAN bus (protocol: docs/protocol.md, docs/cardan.dbc).\n"
            "\n"
            "Options:\n"
            "  --can IFACE          SocketCAN interface (default can0)\n"
            "  --i2c DEVICE         i2c-dev node (default /dev/i2c-1)\n"
            "  --addr A[,B]         sensor address(es): 0x28 or 0x29; two for joint mode\n"
            "                       (A proximal, B distal; default 0x28)\n"
            "  --reset-gpio CHIP:LINE  nRESET of sensor A (active low), e.g. gpiochip0:17\n"
            "  --drdy-gpio CHIP:LINE   data-ready line: samples at its rising edges\n"
            "  --node-id N          CAN node id 1..127 (default 1)\n"
            "  --seq SEQ            rotation sequence XYZ..ZYZ (default XYZ)\n"
            "  --rate HZ            output rate 1..%u Hz (default %u)\n"
            "  --mode segment|joint segment: angles of sensor A; joint: B relative to A\n"
            "  --fixed              integer (fixed-point) arithmetic path\n"
            "  --state-dir DIR      directory for the stored configuration and tare\n"
            "                       (default: none, STORE answers STORAGE)\n"
            "  --help               this text\n"
            "\n"
            "Numbers are decimal (a leading 0 is not octal); --addr also takes 0x hex.\n"
            "A configuration stored with the STORE command replaces --seq, --rate, --mode and\n"
            "--fixed at start-up; the start-up line shows the settings in use.\n"
            "SIGINT or SIGTERM stop the node cleanly (exit status 0).  A GPIO line that cannot\n"
            "be requested (missing, or held by another program) is an error at start-up.\n"
            "While the CAN interface is down the node keeps trying and resumes when it is up;\n"
            "when the interface is removed (adapter unplugged) the node exits with status 1.\n"
            "Exit status: 0 clean shutdown, 1 device error, 2 usage error.\n",
            prog, NODE_BNO055_MAX_RATE_HZ, NODE_RATE_DEFAULT_HZ);
}

/* Decimal digits only (leading zeros are decimal), or with hex != 0 also "0x"/"0X" and hex
 * digits.  0 and *out in [lo, hi], or -1. */
static int parse_uint_base(const char *s, int hex, unsigned long lo, unsigned long hi,
                           unsigned long *out)
{
    char *end = NULL;
    unsigned long v;
    int base = 10;
    if (s == NULL) {
        return -1;
    }
    if (hex && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
        s += 2;
        base = 16;
    }
    /* strtoul would take blanks, signs and (in base 16) a second "0x": digits only here */
    if (*s == '\0' || s[strspn(s, base == 16 ? "0123456789abcdefABCDEF" : "0123456789")] != '\0') {
        return -1;
    }
    errno = 0;
    v = strtoul(s, &end, base);
    if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi) {
        return -1;
    }
    *out = v;
    return 0;
}

/* A decimal number in [lo, hi]. */
static int parse_uint(const char *s, unsigned long lo, unsigned long hi, unsigned long *out)
{
    return parse_uint_base(s, 0, lo, hi, out);
}

/* "CHIP:LINE" -> chip (copied into buf) and line. */
static int parse_gpio(const char *s, char *chip, size_t cap, uint32_t *line)
{
    const char *colon = strrchr(s, ':');
    unsigned long v;
    size_t n;
    if (colon == NULL || colon == s || parse_uint(colon + 1, 0, HAL_GPIO_MAX_LINE, &v) != 0) {
        return -1;
    }
    n = (size_t)(colon - s);
    if (n + 1 > cap) {
        return -1;
    }
    memcpy(chip, s, n);
    chip[n] = '\0';
    *line = (uint32_t)v;
    return 0;
}

typedef struct {
    const char *can_if;
    const char *i2c_dev;
    const char *state_dir;
    uint8_t addr[2];
    uint8_t naddr;
    char reset_chip[128];
    uint32_t reset_line;
    uint8_t has_reset;
    char drdy_chip[128];
    uint32_t drdy_line;
    uint8_t has_drdy;
    node_config cfg;
} options;

/* 1 for the options that take a value. */
static int takes_value(const char *a)
{
    static const char *const names[] = {"--can",       "--i2c",      "--addr", "--reset-gpio",
                                        "--drdy-gpio", "--node-id",  "--seq",  "--rate",
                                        "--mode",      "--state-dir"};
    size_t i;
    for (i = 0; i < sizeof(names) / sizeof(names[0]); i++) {
        if (strcmp(a, names[i]) == 0) {
            return 1;
        }
    }
    return 0;
}

static int parse_args(int argc, char **argv, options *o)
{
    int i;
    unsigned long v;
    memset(o, 0, sizeof(*o));
    o->can_if = "can0";
    o->i2c_dev = "/dev/i2c-1";
    o->addr[0] = 0x28;
    o->naddr = 1;
    node_config_default(&o->cfg, 1);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            return 1;
        }
        if (strcmp(a, "--fixed") == 0) {
            o->cfg.path = NODE_PATH_FIXED;
            continue;
        }
        if (!takes_value(a)) {
            fprintf(stderr, "cardan-node: unknown option %s\n", a);
            return -1;
        }
        if (val == NULL) {
            fprintf(stderr, "cardan-node: %s needs a value\n", a);
            return -1;
        }
        i++;
        if (strcmp(a, "--can") == 0) {
            o->can_if = val;
        } else if (strcmp(a, "--i2c") == 0) {
            o->i2c_dev = val;
        } else if (strcmp(a, "--state-dir") == 0) {
            o->state_dir = val;
        } else if (strcmp(a, "--addr") == 0) {
            char buf[32];
            char *comma;
            if (strlen(val) >= sizeof(buf)) {
                fprintf(stderr, "cardan-node: --addr %s: too long\n", val);
                return -1;
            }
            memcpy(buf, val, strlen(val) + 1);
            comma = strchr(buf, ',');
            if (comma != NULL) {
                *comma = '\0';
            }
            if (parse_uint_base(buf, 1, 0x28, 0x29, &v) != 0) {
                fprintf(stderr, "cardan-node: --addr %s: want 0x28 or 0x29\n", val);
                return -1;
            }
            o->addr[0] = (uint8_t)v;
            o->naddr = 1;
            if (comma != NULL) {
                if (parse_uint_base(comma + 1, 1, 0x28, 0x29, &v) != 0 ||
                    (uint8_t)v == o->addr[0]) {
                    fprintf(stderr, "cardan-node: --addr %s: want 0x28,0x29 or 0x29,0x28\n", val);
                    return -1;
                }
                o->addr[1] = (uint8_t)v;
                o->naddr = 2;
            }
        } else if (strcmp(a, "--reset-gpio") == 0) {
            if (parse_gpio(val, o->reset_chip, sizeof(o->reset_chip), &o->reset_line) != 0) {
                fprintf(stderr, "cardan-node: --reset-gpio %s: want CHIP:LINE\n", val);
                return -1;
            }
            o->has_reset = 1;
        } else if (strcmp(a, "--drdy-gpio") == 0) {
            if (parse_gpio(val, o->drdy_chip, sizeof(o->drdy_chip), &o->drdy_line) != 0) {
                fprintf(stderr, "cardan-node: --drdy-gpio %s: want CHIP:LINE\n", val);
                return -1;
            }
            o->has_drdy = 1;
        } else if (strcmp(a, "--node-id") == 0) {
            if (parse_uint(val, CANP_NODE_ID_MIN, CANP_NODE_ID_MAX, &v) != 0) {
                fprintf(stderr, "cardan-node: --node-id %s: want 1..127\n", val);
                return -1;
            }
            o->cfg.node_id = (uint8_t)v;
        } else if (strcmp(a, "--seq") == 0) {
            cardan_seq seq;
            if (cardan_seq_parse(val, &seq) != CARDAN_OK) {
                fprintf(stderr,
                        "cardan-node: --seq %s: want one of XYZ XZY YXZ YZX ZXY ZYX XYX "
                        "XZX YXY YZY ZXZ ZYZ\n",
                        val);
                return -1;
            }
            o->cfg.seq = (uint8_t)seq;
        } else if (strcmp(a, "--rate") == 0) {
            if (parse_uint(val, 1, NODE_BNO055_MAX_RATE_HZ, &v) != 0) {
                fprintf(stderr, "cardan-node: --rate %s: want 1..%u\n", val,
                        NODE_BNO055_MAX_RATE_HZ);
                return -1;
            }
            o->cfg.rate_hz = (uint16_t)v;
        } else if (strcmp(a, "--mode") == 0) {
            if (strcmp(val, "segment") == 0) {
                o->cfg.mode = NODE_MODE_SEGMENT;
            } else if (strcmp(val, "joint") == 0) {
                o->cfg.mode = NODE_MODE_JOINT;
            } else {
                fprintf(stderr, "cardan-node: --mode %s: want segment or joint\n", val);
                return -1;
            }
        }
    }
    if (o->cfg.mode == NODE_MODE_JOINT && o->naddr < 2) {
        fprintf(stderr, "cardan-node: --mode joint needs two sensors: --addr 0x28,0x29\n");
        return -1;
    }
    o->cfg.outputs = node_default_outputs(o->cfg.mode);
    return 0;
}

static const char *state_name(uint8_t st)
{
    static const char *const names[] = {"BOOT", "INIT", "RUN", "FAULT"};
    return st < 4u ? names[st] : "?";
}

int main(int argc, char **argv)
{
    options o;
    hal_clock clk;
    hal_linux_can lcan;
    hal_linux_i2c li2c;
    hal_linux_gpio lgpio_reset, lgpio_drdy;
    hal_linux_storage lsto;
    hal_can can;
    hal_i2c i2c;
    hal_gpio gpio_reset, gpio_drdy;
    node_bno055 bno[NODE_MAX_SOURCES];
    node_hw hw;
    node n;
    hal_status st;
    int rc = 0;
    uint8_t i;
    uint8_t last_state = 0xFFu;
    struct sigaction sa;

    switch (parse_args(argc, argv, &o)) {
    case 1:
        usage(stdout, argv[0]);
        return 0;
    case 0:
        break;
    default:
        usage(stderr, argv[0]);
        return 2;
    }
    memset(&lcan, 0, sizeof(lcan));
    memset(&li2c, 0, sizeof(li2c));
    lcan.fd = lcan.err_fd = -1;
    li2c.fd = -1;
    li2c.addr = -1;
    memset(&lgpio_reset, 0, sizeof(lgpio_reset));
    memset(&lgpio_drdy, 0, sizeof(lgpio_drdy));
    memset(&hw, 0, sizeof(hw));

    memset(&sa, 0, sizeof(sa));
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0; /* no SA_RESTART: interrupt waits where the HAL lets them */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    hal_linux_clock_init(&clk);
    st = hal_linux_can_open(&lcan, o.can_if, &can);
    if (st != HAL_OK) {
        fprintf(stderr, "cardan-node: CAN interface %s: %s\n", o.can_if, hal_status_str(st));
        return 1;
    }
    st = hal_linux_i2c_open(&li2c, o.i2c_dev, HAL_LINUX_I2C_AUTO, &i2c);
    if (st != HAL_OK) {
        fprintf(stderr, "cardan-node: I2C adapter %s: %s\n", o.i2c_dev, hal_status_str(st));
        rc = 1;
        goto out;
    }
    if (o.has_reset) {
        st = hal_linux_gpio_open(&lgpio_reset, o.reset_chip, "cardan-node", &gpio_reset);
        if (st != HAL_OK) {
            fprintf(stderr, "cardan-node: reset GPIO chip %s: %s\n", o.reset_chip,
                    hal_status_str(st));
            rc = 1;
            goto out;
        }
        /* The driver requests the line itself at its first init and would only report a
         * failure as a sensor FAULT: request it once here (high: nRESET released), then hand
         * it over. */
        st = hal_gpio_request_output(&gpio_reset, o.reset_line, 1);
        if (st == HAL_OK) {
            st = hal_gpio_release(&gpio_reset, o.reset_line);
        }
        if (st != HAL_OK) {
            fprintf(stderr, "cardan-node: reset GPIO line %s:%u: %s\n", o.reset_chip,
                    (unsigned)o.reset_line, hal_status_str(st));
            rc = 1;
            goto out;
        }
    }
    if (o.has_drdy) {
        st = hal_linux_gpio_open(&lgpio_drdy, o.drdy_chip, "cardan-node", &gpio_drdy);
        if (st != HAL_OK) {
            fprintf(stderr, "cardan-node: data-ready GPIO chip %s: %s\n", o.drdy_chip,
                    hal_status_str(st));
            rc = 1;
            goto out;
        }
        hw.has_drdy = 1;
        hw.drdy = gpio_drdy;
        hw.drdy_line = o.drdy_line;
    }
    if (o.state_dir != NULL) {
        st = hal_linux_storage_open(&lsto, o.state_dir, &hw.storage);
        if (st != HAL_OK) {
            fprintf(stderr, "cardan-node: state directory %s: %s\n", o.state_dir,
                    hal_status_str(st));
            rc = 1;
            goto out;
        }
        hw.has_storage = 1;
    }
    hw.clock = clk;
    hw.can = can;
    hw.nsrc = o.naddr;
    for (i = 0; i < o.naddr; i++) {
        bno055_config bc = bno055_config_default;
        bc.addr7 = o.addr[i];
        if (i == 0 && o.has_reset) {
            bc.use_reset_line = 1;
            bc.reset_line = o.reset_line;
        }
        node_bno055_setup(&bno[i], &bc, &i2c, (i == 0 && o.has_reset) ? &gpio_reset : NULL, &clk,
                          &hw.src[i]);
    }
    {
        uint64_t now = 0;
        hal_clock_now_us(&clk, &now);
        if (node_init(&n, &hw, &o.cfg, now) != NODE_OK) {
            fprintf(stderr, "cardan-node: configuration not supported by this hardware\n");
            rc = 2;
            goto out;
        }
    }
    if (o.has_drdy && !node_get_drdy(&n)) {
        /* node_init falls back to clock pacing when the line cannot be requested */
        fprintf(stderr,
                "cardan-node: data-ready GPIO line %s:%u cannot be requested for rising edges "
                "(missing, busy or without interrupt)\n",
                o.drdy_chip, (unsigned)o.drdy_line);
        rc = 1;
        goto out;
    }
    {
        /* the configuration in use: a stored one replaces the command line's */
        const node_config *cfg = node_get_config(&n);
        char addrs[16];
        if (o.naddr > 1) {
            snprintf(addrs, sizeof(addrs), "0x%02x,0x%02x", o.addr[0], o.addr[1]);
        } else {
            snprintf(addrs, sizeof(addrs), "0x%02x", o.addr[0]);
        }
        fprintf(stderr,
                "cardan-node: node %u on %s, %s at %s, %s, %u Hz, %s mode, %s path, %s pacing\n",
                cfg->node_id, o.can_if, o.i2c_dev, addrs, cardan_seq_name((cardan_seq)cfg->seq),
                cfg->rate_hz, cfg->mode == NODE_MODE_JOINT ? "joint" : "segment",
                cfg->path == NODE_PATH_FIXED ? "fixed" : "float",
                node_get_drdy(&n) ? "data-ready" : "clock");
    }
    while (!stop_requested) {
        uint64_t now = 0, next, after = 0;
        hal_can_frame f;
        hal_clock_now_us(&clk, &now);
        next = node_step(&n, now);
        if (node_get_state(&n) != last_state) {
            last_state = node_get_state(&n);
            fprintf(stderr, "cardan-node: state %s\n", state_name(last_state));
        }
        hal_clock_now_us(&clk, &after);
        if (next > after) {
            uint64_t wait = next - after;
            if (wait > 100000u) {
                wait = 100000u; /* bounded: the stop flag is checked at least every 100 ms */
            }
            /* sleep in the CAN receive: a command is handled as soon as it arrives */
            if (hal_can_receive(&can, &f, (uint32_t)wait) == HAL_OK) {
                hal_clock_now_us(&clk, &after);
                node_handle_frame(&n, &f, after);
            }
        }
        if (lcan.gone) {
            /* Removed (e.g. USB adapter unplugged): the sockets are unbound for good, and a
             * re-plugged adapter is a new interface.  Exit: the service manager restarts. */
            fprintf(stderr, "cardan-node: CAN interface %s was removed\n", o.can_if);
            rc = 1;
            break;
        }
    }
    {
        uint16_t se = 0, te = 0, bc = 0;
        const node_output *out = node_get_output(&n);
        node_get_counters(&n, &se, &te, &bc);
        fprintf(stderr,
                "cardan-node: stopped (last sample %u); sensor errors %u, tx errors %u, bad "
                "commands %u\n",
                out->sample, se, te, bc);
    }
out:
    hal_linux_can_close(&lcan);
    hal_linux_i2c_close(&li2c);
    hal_linux_gpio_close(&lgpio_reset);
    hal_linux_gpio_close(&lgpio_drdy);
    return rc;
}
