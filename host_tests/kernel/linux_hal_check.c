/* SPDX-License-Identifier: MIT */
/**
 * @file linux_hal_check.c
 * @brief Kernel tests of the Linux HAL backend against vcan0, i2c-stub and gpio-sim (UML guest).
 *
 * Runs inside the user-mode Linux guest of `make test-kernel`, whose devices
 * are described at the top of tools/uml/run-guest.sh (CARDAN_* environment).
 * The references are independent of the backend: a second raw socket,
 * candump/cansend, i2cget/i2cset, and gpio-sim's sysfs attributes.  Waits
 * are bounded; elapsed times are only checked from below (a timeout never
 * returns early).  Outside the guest every case prints SKIP.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/i2c.h>
#include <net/if.h>
#include <poll.h>
#include <stdint.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "hal_linux.h"
#include "testlib.h"

static int in_guest(void)
{
    const char *g = getenv("CARDAN_UML_GUEST");
    if (g == NULL || strcmp(g, "1") != 0) {
        test_skip("runs only inside the UML guest (make test-kernel)");
        return 0;
    }
    return 1;
}

static const char *env(const char *name, const char *def)
{
    const char *v = getenv(name);
    return (v != NULL && v[0] != '\0') ? v : def;
}

static uint64_t mono_us(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) {
        return 0;
    }
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

/* Runs a shell command; returns its first output line in out (may be NULL). */
static int run(const char *cmd, char *out, size_t n)
{
    FILE *p = popen(cmd, "r");
    int rc;
    if (p == NULL) {
        return -1;
    }
    if (out != NULL && n > 0) {
        out[0] = '\0';
        if (fgets(out, (int)n, p) != NULL) {
            out[strcspn(out, "\n")] = '\0';
        }
    }
    while (fgetc(p) != EOF) {
    }
    rc = pclose(p);
    return rc;
}

/* ---- CAN ------------------------------------------------------------------ */

static const char *can_if(void)
{
    return env("CARDAN_CAN_IF", "vcan0");
}

/* A plain SocketCAN reference socket (FD enabled), bound to the interface. */
static int ref_socket(void)
{
    struct sockaddr_can a;
    const int on = 1;
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0) {
        return -1;
    }
    memset(&a, 0, sizeof(a));
    a.can_family = AF_CAN;
    a.can_ifindex = (int)if_nametoindex(can_if());
    if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) != 0 ||
        bind(s, (struct sockaddr *)&a, sizeof(a)) != 0) {
        (void)close(s);
        return -1;
    }
    return s;
}

/* A reference socket and the backend's CAN, both on the test interface (each checked); returns
 * the socket (-1 when it failed). */
static int open_with_ref(hal_linux_can *c, hal_can *can)
{
    const int s = ref_socket();
    CHECK(s >= 0, "reference socket");
    CHECK(hal_linux_can_open(c, can_if(), can) == HAL_OK, "open");
    return s;
}

static ssize_t ref_read(int s, struct canfd_frame *f, int timeout_ms)
{
    struct pollfd p = {s, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) != 1) {
        return -1;
    }
    return read(s, f, sizeof(*f));
}

static int can_receivers(void)
{
    char cmd[200];
    char out[32];
    (void)snprintf(cmd, sizeof(cmd), "cat /proc/net/can/rcvlist_* 2>/dev/null | grep -c ' %s '",
                   can_if());
    (void)run(cmd, out, sizeof(out));
    return atoi(out);
}

static void test_can_open_reports_fd_and_error_active(void)
{
    hal_linux_can c;
    hal_can can;
    hal_can_status st;
    if (!in_guest()) {
        return;
    }
    CHECK(hal_linux_can_open(&c, can_if(), &can) == HAL_OK, "open %s", can_if());
    CHECK(c.fd_capable == 1, "vcan0 has mtu 72: FD capable");
    CHECK(hal_can_get_state(&can, &st) == HAL_OK && st.state == HAL_CAN_ERROR_ACTIVE &&
              st.counters_known == 0,
          "error-active, counters unknown on vcan");
    CHECK(hal_can_recover(&can) == HAL_OK, "recover when not bus-off");
    hal_linux_can_close(&c);
    CHECK(c.fd == -1 && c.err_fd == -1, "closed");
    hal_linux_can_close(&c);
}

static void test_can_sent_frames_reach_a_second_socket(void)
{
    hal_linux_can c;
    hal_can can;
    hal_can_frame f;
    struct canfd_frame r = {0};
    int s;
    ssize_t n;
    uint8_t i;
    if (!in_guest()) {
        return;
    }
    s = open_with_ref(&c, &can);
    memset(&f, 0, sizeof(f));
    f.id = 0x123;
    f.len = 4;
    f.data[0] = 0xDE;
    f.data[1] = 0xAD;
    f.data[2] = 0xBE;
    f.data[3] = 0xEF;
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK, "send classic");
    n = ref_read(s, &r, 2000);
    CHECK(n == (ssize_t)CAN_MTU && r.can_id == 0x123 && r.len == 4 && r.data[0] == 0xDE &&
              r.data[3] == 0xEF,
          "classic seen: n=%zd id=0x%x len=%u", n, (unsigned)r.can_id, (unsigned)r.len);
    memset(&f, 0, sizeof(f));
    f.id = 0x1ABCDEF0;
    f.flags = HAL_CAN_FLAG_EXT | HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS;
    f.len = 64;
    for (i = 0; i < 64; i++) {
        f.data[i] = (uint8_t)(i * 3u + 1u);
    }
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK, "send FD");
    n = ref_read(s, &r, 2000);
    CHECK(n == (ssize_t)CANFD_MTU && r.can_id == (0x1ABCDEF0u | CAN_EFF_FLAG) && r.len == 64 &&
              (r.flags & CANFD_BRS) != 0 && r.data[63] == (uint8_t)(63 * 3 + 1),
          "FD seen: n=%zd id=0x%x len=%u flags=0x%x", n, (unsigned)r.can_id, (unsigned)r.len,
          (unsigned)r.flags);
    memset(&f, 0, sizeof(f));
    f.id = 0x7FF;
    f.flags = HAL_CAN_FLAG_RTR;
    f.len = 2;
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK, "send remote frame");
    n = ref_read(s, &r, 2000);
    CHECK(n == (ssize_t)CAN_MTU && r.can_id == (0x7FFu | CAN_RTR_FLAG) && r.len == 2,
          "remote frame seen: id=0x%x len=%u", (unsigned)r.can_id, (unsigned)r.len);
    hal_linux_can_close(&c);
    if (s >= 0) {
        (void)close(s);
    }
}

static void test_can_sent_frames_are_logged_by_candump(void)
{
    hal_linux_can c;
    hal_can can;
    hal_can_frame f;
    char cmd[200];
    char line[300];
    FILE *p;
    int n0;
    int i;
    if (!in_guest()) {
        return;
    }
    CHECK(hal_linux_can_open(&c, can_if(), &can) == HAL_OK, "open");
    n0 = can_receivers();
    (void)snprintf(cmd, sizeof(cmd), "candump -L -n 1 -T 10000 %s,321:7FF", can_if());
    p = popen(cmd, "r");
    CHECK(p != NULL, "candump started");
    for (i = 0; i < 200 && can_receivers() <= n0; i++) {
        (void)usleep(50000);
    }
    CHECK(can_receivers() > n0, "candump bound its socket");
    memset(&f, 0, sizeof(f));
    f.id = 0x321;
    f.len = 3;
    f.data[0] = 0x01;
    f.data[1] = 0x02;
    f.data[2] = 0xFF;
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK, "send");
    line[0] = '\0';
    if (p != NULL) {
        if (fgets(line, sizeof(line), p) == NULL) {
            line[0] = '\0';
        }
        (void)pclose(p);
    }
    line[strcspn(line, "\n")] = '\0';
    CHECK(strstr(line, " 321#0102FF") != NULL, "candump printed '%s'", line);
    hal_linux_can_close(&c);
}

static void test_can_frames_from_cansend_are_received(void)
{
    hal_linux_can c;
    hal_can can;
    hal_can_frame f;
    char cmd[400];
    char hex[129];
    uint64_t t0, t1;
    int i;
    if (!in_guest()) {
        return;
    }
    CHECK(hal_linux_can_open(&c, can_if(), &can) == HAL_OK, "open");
    t0 = mono_us();
    (void)snprintf(cmd, sizeof(cmd), "cansend %s 1F334455#1122334455667788", can_if());
    CHECK(run(cmd, NULL, 0) == 0, "cansend ext");
    t1 = mono_us();
    memset(&f, 0, sizeof(f));
    CHECK(hal_can_receive(&can, &f, 2000000) == HAL_OK, "receive");
    CHECK(f.id == 0x1F334455 && f.flags == HAL_CAN_FLAG_EXT && f.len == 8 && f.data[0] == 0x11 &&
              f.data[7] == 0x88,
          "ext frame id=0x%x flags=0x%x len=%u", (unsigned)f.id, f.flags, f.len);
    CHECK(f.timestamp_us >= t0 && f.timestamp_us <= mono_us(),
          "stamped between the send and now (%llu >= %llu, cansend done at %llu)",
          (unsigned long long)f.timestamp_us, (unsigned long long)t0, (unsigned long long)t1);
    for (i = 0; i < 64; i++) {
        (void)snprintf(hex + 2 * i, 3, "%02X", (unsigned)(255 - i));
    }
    (void)snprintf(cmd, sizeof(cmd), "cansend %s 456##1%s", can_if(), hex);
    CHECK(run(cmd, NULL, 0) == 0, "cansend FD");
    CHECK(hal_can_receive(&can, &f, 2000000) == HAL_OK, "receive FD");
    CHECK(f.id == 0x456 && f.flags == (HAL_CAN_FLAG_FD | HAL_CAN_FLAG_BRS) && f.len == 64 &&
              f.data[0] == 255 && f.data[63] == 192,
          "FD frame id=0x%x flags=0x%x len=%u", (unsigned)f.id, f.flags, f.len);
    (void)snprintf(cmd, sizeof(cmd), "cansend %s 0AB#R3", can_if());
    CHECK(run(cmd, NULL, 0) == 0, "cansend RTR");
    CHECK(hal_can_receive(&can, &f, 2000000) == HAL_OK && f.id == 0xAB &&
              f.flags == HAL_CAN_FLAG_RTR && f.len == 3,
          "remote frame id=0x%x flags=0x%x len=%u", (unsigned)f.id, f.flags, f.len);
    t0 = mono_us();
    CHECK(hal_can_receive(&can, &f, 30000) == HAL_ERR_TIMEOUT, "nothing more: timeout");
    CHECK(mono_us() - t0 >= 30000, "the timeout did not return early");
    hal_linux_can_close(&c);
}

static void test_can_filters(void)
{
    hal_linux_can c;
    hal_can can;
    hal_can_frame f = {0};
    const hal_can_filter flt[2] = {{0x100, 0x7FF, HAL_CAN_FILTER_STD},
                                   {0x18000000, 0x1F000000, HAL_CAN_FILTER_EXT}};
    const hal_can_filter any = {0x100, 0x7FF, HAL_CAN_FILTER_ANY};
    char cmd[200];
    if (!in_guest()) {
        return;
    }
    CHECK(hal_linux_can_open(&c, can_if(), &can) == HAL_OK, "open");
    CHECK(hal_can_set_filters(&can, flt, 2) == HAL_OK, "set filters");
    (void)snprintf(cmd, sizeof(cmd),
                   "cansend %s 101#01 && cansend %s 00000100#02 && cansend %s 100#03 && "
                   "cansend %s 17FFFFFF#04 && cansend %s 18FF00AA#05",
                   can_if(), can_if(), can_if(), can_if(), can_if());
    CHECK(run(cmd, NULL, 0) == 0, "cansend x5");
    CHECK(hal_can_receive(&can, &f, 2000000) == HAL_OK && f.id == 0x100 && f.flags == 0 &&
              f.data[0] == 3,
          "standard 0x100 passes (id=0x%x data=%u)", (unsigned)f.id, f.data[0]);
    CHECK(hal_can_receive(&can, &f, 2000000) == HAL_OK && f.id == 0x18FF00AA &&
              f.flags == HAL_CAN_FLAG_EXT && f.data[0] == 5,
          "extended 0x18FF00AA passes (id=0x%x data=%u)", (unsigned)f.id, f.data[0]);
    CHECK(hal_can_receive(&can, &f, 50000) == HAL_ERR_TIMEOUT, "the other three were filtered");
    CHECK(hal_can_set_filters(&can, &any, 1) == HAL_OK, "format-agnostic filter");
    (void)snprintf(cmd, sizeof(cmd), "cansend %s 00000100#06 && cansend %s 100#07", can_if(),
                   can_if());
    CHECK(run(cmd, NULL, 0) == 0, "cansend x2");
    CHECK(hal_can_receive(&can, &f, 2000000) == HAL_OK && f.flags == HAL_CAN_FLAG_EXT &&
              f.data[0] == 6,
          "ANY passes the extended id 0x100");
    CHECK(hal_can_receive(&can, &f, 2000000) == HAL_OK && f.flags == 0 && f.data[0] == 7,
          "ANY passes the standard id 0x100");
    CHECK(hal_can_set_filters(&can, NULL, 0) == HAL_OK, "no filters");
    (void)snprintf(cmd, sizeof(cmd), "cansend %s 100#08", can_if());
    CHECK(run(cmd, NULL, 0) == 0, "cansend");
    CHECK(hal_can_receive(&can, &f, 50000) == HAL_ERR_TIMEOUT, "n = 0 receives nothing");
    hal_linux_can_close(&c);
}

/* Sends an error frame (as a CAN driver would) from a reference socket. */
static int send_error_frame(int s, canid_t cls, uint8_t d1, uint8_t tec, uint8_t rec)
{
    struct can_frame e;
    memset(&e, 0, sizeof(e));
    e.can_id = CAN_ERR_FLAG | cls;
    e.len = CAN_ERR_DLC;
    e.data[1] = d1;
    e.data[6] = tec;
    e.data[7] = rec;
    return write(s, &e, sizeof(e)) == (ssize_t)sizeof(e) ? 0 : -1;
}

static void test_can_error_frames_set_the_state(void)
{
    hal_linux_can c;
    hal_can can;
    hal_can_status st = {0};
    hal_can_frame f;
    int s;
    int i;
    if (!in_guest()) {
        return;
    }
    s = open_with_ref(&c, &can);
    CHECK(send_error_frame(s, CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_TX_PASSIVE, 130, 7) == 0,
          "inject controller error-passive (vcan loops it back)");
    for (i = 0; i < 100; i++) {
        CHECK(hal_can_get_state(&can, &st) == HAL_OK, "get_state");
        if (c.error_frames > 0) {
            break;
        }
        (void)usleep(10000);
    }
    if (c.error_frames == 0) {
        test_skip("vcan does not deliver error frames written by user space here");
        hal_linux_can_close(&c);
        (void)close(s);
        return;
    }
    CHECK(st.state == HAL_CAN_ERROR_PASSIVE && st.counters_known == 1 && st.tx_errors == 130 &&
              st.rx_errors == 7,
          "passive 130/7: state %d known %u tec %u rec %u", st.state, st.counters_known,
          st.tx_errors, st.rx_errors);
    memset(&f, 0, sizeof(f));
    f.id = 0x55;
    f.len = 1;
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK, "error-passive still sends");
    CHECK(send_error_frame(s, CAN_ERR_BUSOFF, 0, 0, 0) == 0, "inject bus-off");
    for (i = 0; i < 100 && c.error_frames < 2; i++) {
        (void)usleep(10000);
        CHECK(hal_can_get_state(&can, &st) == HAL_OK, "get_state");
    }
    CHECK(st.state == HAL_CAN_BUS_OFF, "bus-off (state %d)", st.state);
    CHECK(hal_can_send(&can, &f, 100000) == HAL_ERR_BUS_OFF, "send while bus-off");
    CHECK(hal_can_recover(&can) == HAL_ERR_UNSUPPORTED, "recover: left to restart-ms");
    CHECK(send_error_frame(s, CAN_ERR_RESTARTED, 0, 0, 0) == 0, "inject restarted");
    for (i = 0; i < 100 && c.error_frames < 3; i++) {
        (void)usleep(10000);
        CHECK(hal_can_get_state(&can, &st) == HAL_OK, "get_state");
    }
    CHECK(st.state == HAL_CAN_ERROR_ACTIVE, "restarted: error-active (state %d)", st.state);
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK && hal_can_recover(&can) == HAL_OK,
          "sends again");
    hal_linux_can_close(&c);
    (void)close(s);
}

/* Bus-off, then the interface taken down and up (what an operator or a network manager does
 * instead of `type can restart`): the kernel sends no "restarted" error frame then, only its
 * ENETDOWN notice to every bound socket.  The state must return to error-active (counters
 * unknown) and frames must reach a second socket again. */
static void test_can_down_up_ends_bus_off(void)
{
    hal_linux_can c;
    hal_can can;
    hal_can_status st = {0};
    hal_can_frame f;
    struct canfd_frame r;
    char cmd[200];
    ssize_t n;
    int s;
    int i;
    if (!in_guest()) {
        return;
    }
    s = open_with_ref(&c, &can);
    CHECK(send_error_frame(s, CAN_ERR_CRTL | CAN_ERR_CNT, CAN_ERR_CRTL_TX_PASSIVE, 200, 3) == 0 &&
              send_error_frame(s, CAN_ERR_BUSOFF, 0, 0, 0) == 0,
          "inject error-passive 200/3, then bus-off");
    for (i = 0; i < 100 && c.error_frames < 2; i++) {
        (void)usleep(10000);
        CHECK(hal_can_get_state(&can, &st) == HAL_OK, "get_state");
    }
    if (c.error_frames < 2) {
        test_skip("vcan does not deliver error frames written by user space here");
        hal_linux_can_close(&c);
        (void)close(s);
        return;
    }
    (void)close(s);
    memset(&r, 0, sizeof(r));
    memset(&f, 0, sizeof(f));
    f.id = 0x2A5;
    f.len = 2;
    f.data[0] = 0x5A;
    f.data[1] = 0xA5;
    CHECK(st.state == HAL_CAN_BUS_OFF && st.counters_known == 1 && st.tx_errors == 200,
          "bus-off, counters 200 (state %d known %u tec %u)", st.state, st.counters_known,
          st.tx_errors);
    CHECK(hal_can_send(&can, &f, 100000) == HAL_ERR_BUS_OFF, "send while bus-off");
    (void)snprintf(cmd, sizeof(cmd), "ip link set %s down && ip link set %s up", can_if(),
                   can_if());
    CHECK(run(cmd, NULL, 0) == 0, "%s down, up", cmd);
    s = ref_socket(); /* a fresh one: the old would report the ENETDOWN notice first */
    CHECK(s >= 0, "reference socket after the down/up");
    CHECK(hal_can_get_state(&can, &st) == HAL_OK && st.state == HAL_CAN_ERROR_ACTIVE &&
              st.counters_known == 0 && c.downs == 1 && c.gone == 0,
          "after down/up: error-active, counters unknown (state %d known %u downs %u gone %u)",
          st.state, st.counters_known, (unsigned)c.downs, c.gone);
    CHECK(hal_can_recover(&can) == HAL_OK, "recover: nothing to do");
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK, "send after the down/up");
    n = ref_read(s, &r, 2000);
    CHECK(n == (ssize_t)CAN_MTU && r.can_id == 0x2A5 && r.len == 2 && r.data[0] == 0x5A &&
              r.data[1] == 0xA5,
          "the frame reached a second socket (n=%zd id=0x%x)", n, (unsigned)r.can_id);
    f.id = 0x2A6;
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK, "and the next one");
    n = ref_read(s, &r, 2000);
    CHECK(n == (ssize_t)CAN_MTU && r.can_id == 0x2A6, "seen (n=%zd id=0x%x)", n,
          (unsigned)r.can_id);
    /* The same with bus-off, down, the first send while still down, then up: */
    CHECK(send_error_frame(s, CAN_ERR_BUSOFF, 0, 0, 0) == 0, "bus-off again");
    for (i = 0; i < 100 && c.error_frames < 3; i++) {
        (void)usleep(10000);
        CHECK(hal_can_get_state(&can, &st) == HAL_OK, "get_state");
    }
    CHECK(st.state == HAL_CAN_BUS_OFF, "bus-off (state %d)", st.state);
    (void)close(s);
    (void)snprintf(cmd, sizeof(cmd), "ip link set %s down", can_if());
    CHECK(run(cmd, NULL, 0) == 0, "%s", cmd);
    CHECK(hal_can_send(&can, &f, 100000) == HAL_ERR_NO_DEVICE && c.gone == 0,
          "send while down: NO_DEVICE, not gone");
    CHECK(hal_can_get_state(&can, &st) == HAL_OK && st.state == HAL_CAN_ERROR_ACTIVE,
          "down: bus-off cleared (state %d)", st.state);
    (void)snprintf(cmd, sizeof(cmd), "ip link set %s up", can_if());
    CHECK(run(cmd, NULL, 0) == 0, "%s", cmd);
    s = ref_socket();
    CHECK(s >= 0, "reference socket");
    f.id = 0x2A7;
    CHECK(hal_can_send(&can, &f, 100000) == HAL_OK, "send once up again");
    n = ref_read(s, &r, 2000);
    CHECK(n == (ssize_t)CAN_MTU && r.can_id == 0x2A7, "seen (n=%zd id=0x%x)", n,
          (unsigned)r.can_id);
    hal_linux_can_close(&c);
    if (s >= 0) {
        (void)close(s);
    }
}

static void test_can_missing_and_classic_interfaces(void)
{
    hal_linux_can c;
    hal_can can;
    hal_can_frame f;
    if (!in_guest()) {
        return;
    }
    CHECK(hal_linux_can_open(&c, "vcan9", &can) == HAL_ERR_NO_DEVICE, "missing vcan9");
    CHECK(hal_linux_can_open(&c, "lo", &can) == HAL_ERR_NO_DEVICE, "lo is not CAN");
    CHECK(c.fd == -1 && c.err_fd == -1, "nothing left open");
    CHECK(run("ip link add dev vcan1 type vcan && ip link set vcan1 mtu 16 && "
              "ip link set vcan1 up",
              NULL, 0) == 0,
          "classic vcan1");
    CHECK(hal_linux_can_open(&c, "vcan1", &can) == HAL_OK && c.fd_capable == 0, "open vcan1");
    memset(&f, 0, sizeof(f));
    f.id = 0x10;
    f.flags = HAL_CAN_FLAG_FD;
    f.len = 12;
    CHECK(hal_can_send(&can, &f, 1000) == HAL_ERR_UNSUPPORTED, "FD on a classic interface");
    CHECK(run("ip link set vcan1 down", NULL, 0) == 0, "vcan1 down");
    f.flags = 0;
    f.len = 1;
    CHECK(hal_can_send(&can, &f, 1000) == HAL_ERR_NO_DEVICE, "send on a downed interface");
    CHECK(c.gone == 0, "down is not gone");
    CHECK(run("ip link del dev vcan1", NULL, 0) == 0, "vcan1 deleted");
    CHECK(hal_can_receive(&can, &f, 1000) != HAL_OK, "receive on a deleted interface fails");
    CHECK(hal_can_send(&can, &f, 1000) == HAL_ERR_NO_DEVICE && c.gone == 1,
          "send on a deleted interface: NO_DEVICE, gone (%u)", c.gone);
    /* A new interface of the same name is a new interface: the old sockets stay unbound. */
    CHECK(run("ip link add dev vcan1 type vcan && ip link set vcan1 up", NULL, 0) == 0,
          "vcan1 re-created");
    CHECK(hal_can_send(&can, &f, 1000) == HAL_ERR_NO_DEVICE && c.gone == 1,
          "the old instance still cannot send");
    hal_linux_can_close(&c);
    CHECK(hal_linux_can_open(&c, "vcan1", &can) == HAL_OK && c.gone == 0, "opened again by name");
    CHECK(hal_can_send(&can, &f, 1000) == HAL_OK, "and sends");
    hal_linux_can_close(&c);
    CHECK(run("ip link del dev vcan1", NULL, 0) == 0, "vcan1 deleted");
}

/* ---- I2C ------------------------------------------------------------------ */

static const char *i2c_dev(void)
{
    return env("CARDAN_I2C_DEV", "/dev/i2c-0");
}

static int i2cget(unsigned addr, unsigned reg)
{
    char cmd[120];
    char out[32];
    (void)snprintf(cmd, sizeof(cmd), "i2cget -y %s 0x%02x 0x%02x", env("CARDAN_I2C_BUS", "0"), addr,
                   reg);
    if (run(cmd, out, sizeof(out)) != 0) {
        return -1;
    }
    return (int)strtol(out, NULL, 16);
}

static int i2cset(unsigned addr, unsigned reg, unsigned v)
{
    char cmd[120];
    (void)snprintf(cmd, sizeof(cmd), "i2cset -y %s 0x%02x 0x%02x 0x%02x",
                   env("CARDAN_I2C_BUS", "0"), addr, reg, v);
    return run(cmd, NULL, 0);
}

static void test_i2c_stub_takes_the_smbus_path(void)
{
    hal_linux_i2c b;
    hal_i2c i2c;
    if (!in_guest()) {
        return;
    }
    CHECK(hal_linux_i2c_open(&b, i2c_dev(), HAL_LINUX_I2C_AUTO, &i2c) == HAL_OK, "open %s",
          i2c_dev());
    CHECK((b.funcs & I2C_FUNC_I2C) == 0, "i2c-stub has no plain I2C (funcs 0x%lx)", b.funcs);
    CHECK(b.mode == HAL_LINUX_I2C_SMBUS, "so AUTO chose the SMBus path");
    CHECK(hal_i2c_probe(&i2c, 0x28, 10000) == HAL_OK, "probe 0x28");
    CHECK(hal_i2c_probe(&i2c, 0x29, 10000) == HAL_OK, "probe 0x29");
    CHECK(hal_i2c_probe(&i2c, 0x30, 10000) == HAL_ERR_NACK_ADDR, "probe 0x30: NACK");
    hal_linux_i2c_close(&b);
}

static void test_i2c_registers_written_by_the_backend_read_by_i2cget(void)
{
    hal_linux_i2c b;
    hal_i2c i2c;
    uint8_t wr[41];
    uint8_t wrap[33];
    size_t i;
    if (!in_guest()) {
        return;
    }
    CHECK(hal_linux_i2c_open(&b, i2c_dev(), HAL_LINUX_I2C_AUTO, &i2c) == HAL_OK, "open");
    wr[0] = 0x10; /* register address, then 40 bytes: two SMBus blocks (32 + 8) */
    for (i = 1; i < sizeof(wr); i++) {
        wr[i] = (uint8_t)(0x80u + i);
    }
    CHECK(hal_i2c_write(&i2c, 0x28, wr, sizeof(wr), 10000) == HAL_OK, "block write");
    CHECK(i2cget(0x28, 0x10) == 0x81 && i2cget(0x28, 0x2F) == 0xA0 && i2cget(0x28, 0x30) == 0xA1 &&
              i2cget(0x28, 0x37) == 0xA8,
          "i2cget: %d %d %d %d", i2cget(0x28, 0x10), i2cget(0x28, 0x2F), i2cget(0x28, 0x30),
          i2cget(0x28, 0x37));
    CHECK(i2cget(0x29, 0x10) != 0x81 || i2cget(0x29, 0x37) != 0xA8, "0x29 not written");
    wrap[0] = 0xF0; /* 32 bytes from 0xF0: the register address wraps to 0x00 */
    for (i = 1; i < sizeof(wrap); i++) {
        wrap[i] = (uint8_t)i;
    }
    CHECK(hal_i2c_write(&i2c, 0x29, wrap, sizeof(wrap), 10000) == HAL_OK, "wrapping write");
    CHECK(i2cget(0x29, 0xF0) == 1 && i2cget(0x29, 0xFF) == 16 && i2cget(0x29, 0x00) == 17 &&
              i2cget(0x29, 0x0F) == 32,
          "wrapped: %d %d %d %d", i2cget(0x29, 0xF0), i2cget(0x29, 0xFF), i2cget(0x29, 0x00),
          i2cget(0x29, 0x0F));
    hal_linux_i2c_close(&b);
}

static void test_i2c_registers_set_by_i2cset_read_by_the_backend(void)
{
    hal_linux_i2c b;
    hal_i2c i2c;
    uint8_t rd[45];
    const uint8_t reg = 0x40;
    const uint8_t reg2 = 0x44;
    size_t i;
    int ok = 1;
    if (!in_guest()) {
        return;
    }
    for (i = 0; i < sizeof(rd); i++) {
        ok &= i2cset(0x28, (unsigned)(0x40 + i), (unsigned)(0x30 + i)) == 0;
    }
    CHECK(ok, "i2cset x45");
    CHECK(hal_linux_i2c_open(&b, i2c_dev(), HAL_LINUX_I2C_AUTO, &i2c) == HAL_OK, "open");
    memset(rd, 0, sizeof(rd));
    CHECK(hal_i2c_write_read(&i2c, 0x28, &reg, 1, rd, sizeof(rd), 10000) == HAL_OK,
          "write_read 45 bytes (32 + 13)");
    for (i = 0; i < sizeof(rd); i++) {
        CHECK(rd[i] == 0x30 + i, "reg 0x%02zx: 0x%02x", 0x40 + i, rd[i]);
    }
    CHECK(hal_i2c_write(&i2c, 0x28, &reg2, 1, 10000) == HAL_OK, "set the pointer");
    memset(rd, 0, sizeof(rd));
    CHECK(hal_i2c_read(&i2c, 0x28, rd, 3, 10000) == HAL_OK, "read from the pointer");
    CHECK(rd[0] == 0x34 && rd[1] == 0x35 && rd[2] == 0x36, "pointer read %02x %02x %02x", rd[0],
          rd[1], rd[2]);
    hal_linux_i2c_close(&b);
}

static void test_i2c_errors_on_the_stub(void)
{
    hal_linux_i2c b;
    hal_i2c i2c;
    const uint8_t wr[3] = {0x00, 0x01, 0x02};
    uint8_t rd[4];
    hal_status st;
    if (!in_guest()) {
        return;
    }
    CHECK(hal_linux_i2c_open(&b, i2c_dev(), HAL_LINUX_I2C_AUTO, &i2c) == HAL_OK, "open");
    CHECK(hal_i2c_write_read(&i2c, 0x30, wr, 1, rd, 2, 10000) == HAL_ERR_NACK_ADDR,
          "read from a missing address");
    CHECK(hal_i2c_write(&i2c, 0x31, wr, 3, 10000) == HAL_ERR_NACK_ADDR,
          "write to a missing address");
    CHECK(hal_i2c_read(&i2c, 0x30, rd, 1, 10000) == HAL_ERR_NACK_ADDR, "plain read, missing");
    CHECK(hal_i2c_write_read(&i2c, 0x28, wr, 2, rd, 2, 10000) == HAL_ERR_UNSUPPORTED,
          "2-byte write then read has no SMBus form");
    CHECK(hal_i2c_probe(&i2c, 0x28, 10000) == HAL_OK, "the bus still works");
    hal_linux_i2c_close(&b);
    /* Forced I2C_RDWR on an SMBus-only adapter: the kernel refuses. */
    CHECK(hal_linux_i2c_open(&b, i2c_dev(), HAL_LINUX_I2C_RDWR, &i2c) == HAL_OK, "open RDWR");
    st = hal_i2c_write_read(&i2c, 0x28, wr, 1, rd, 2, 10000);
    CHECK(st == HAL_ERR_UNSUPPORTED, "I2C_RDWR on i2c-stub: %s", hal_status_str(st));
    st = hal_i2c_write(&i2c, 0x28, wr, 3, 10000);
    CHECK(st == HAL_ERR_UNSUPPORTED, "I2C_RDWR write on i2c-stub: %s", hal_status_str(st));
    hal_linux_i2c_close(&b);
    CHECK(hal_linux_i2c_open(&b, "/dev/i2c-9", HAL_LINUX_I2C_AUTO, &i2c) == HAL_ERR_NO_DEVICE,
          "missing adapter");
}

/* ---- GPIO ----------------------------------------------------------------- */

static const char *gpio_chip(void)
{
    return env("CARDAN_GPIO_CHIP", "/dev/gpiochip0");
}

static int sim_write(unsigned line, const char *what, const char *value)
{
    char path[300];
    FILE *f;
    int rc;
    (void)snprintf(path, sizeof(path), "%s/sim_gpio%u/%s", env("CARDAN_GPIO_SIM_SYSFS", "."), line,
                   what);
    f = fopen(path, "w");
    if (f == NULL) {
        return -1;
    }
    rc = fputs(value, f) >= 0 ? 0 : -1;
    return (fclose(f) == 0 && rc == 0) ? 0 : -1;
}

static int sim_value(unsigned line)
{
    char path[300];
    FILE *f;
    int v = -1;
    (void)snprintf(path, sizeof(path), "%s/sim_gpio%u/value", env("CARDAN_GPIO_SIM_SYSFS", "."),
                   line);
    f = fopen(path, "r");
    if (f == NULL) {
        return -1;
    }
    if (fscanf(f, "%d", &v) != 1) {
        v = -1;
    }
    (void)fclose(f);
    return v;
}

static int gpio_open(hal_linux_gpio *g, hal_gpio *gpio)
{
    hal_status st = hal_linux_gpio_open(g, gpio_chip(), "hal-check", gpio);
    if (st == HAL_ERR_UNSUPPORTED) {
        test_skip("libhal_linux.a was built without libgpiod v1 (see the build NOTE)");
        return 0;
    }
    CHECK(st == HAL_OK, "open %s: %s", gpio_chip(), hal_status_str(st));
    return st == HAL_OK;
}

static void test_gpio_edges_reach_wait_edge_with_timestamps(void)
{
    hal_linux_gpio g;
    hal_gpio gpio;
    hal_gpio_event ev = {0};
    uint64_t t0, t1, t2, t3;
    uint8_t v = 9;
    if (!in_guest() || !gpio_open(&g, &gpio)) {
        return;
    }
    CHECK(sim_write(0, "pull", "pull-down") == 0, "start low");
    CHECK(hal_gpio_request_input(&gpio, 0, HAL_EDGE_BOTH) == HAL_OK, "request drdy, both edges");
    CHECK(hal_gpio_get(&gpio, 0, &v) == HAL_OK && v == 0, "low (%u)", v);
    /* The request is live (the kernel queues events from now on): make the
     * edge, then wait for it. */
    t0 = mono_us();
    CHECK(sim_write(0, "pull", "pull-up") == 0, "pull up");
    t1 = mono_us();
    CHECK(hal_gpio_wait_edge(&gpio, 0, HAL_EDGE_BOTH, 2000000, &ev) == HAL_OK, "rising edge");
    t2 = mono_us();
    CHECK(ev.edge == HAL_EDGE_RISING, "rising (%d)", ev.edge);
    /* gpio-sim raises its interrupt from deferred work, so the kernel's stamp
     * can follow the end of the pull write: bounded by the wait's return. */
    CHECK(ev.timestamp_us >= t0 && ev.timestamp_us <= t2,
          "stamp %llu within [pull write %llu, wait returned %llu]",
          (unsigned long long)ev.timestamp_us, (unsigned long long)t0, (unsigned long long)t2);
    test_figure("gpio-sim edge stamp after the pull write returned", "%lld us",
                (long long)ev.timestamp_us - (long long)t1);
    CHECK(hal_gpio_get(&gpio, 0, &v) == HAL_OK && v == 1, "high (%u)", v);
    /* falling then rising; waiting for rising only skips the falling one */
    t2 = mono_us();
    CHECK(sim_write(0, "pull", "pull-down") == 0 && sim_write(0, "pull", "pull-up") == 0,
          "down, up");
    CHECK(hal_gpio_wait_edge(&gpio, 0, HAL_EDGE_RISING, 2000000, &ev) == HAL_OK &&
              ev.edge == HAL_EDGE_RISING,
          "the rising edge after the falling one");
    t3 = mono_us();
    CHECK(ev.timestamp_us >= t2 && ev.timestamp_us <= t3, "stamp %llu in [%llu, %llu]",
          (unsigned long long)ev.timestamp_us, (unsigned long long)t2, (unsigned long long)t3);
    t0 = mono_us();
    CHECK(hal_gpio_wait_edge(&gpio, 0, HAL_EDGE_BOTH, 20000, &ev) == HAL_ERR_TIMEOUT,
          "no further edge: timeout");
    CHECK(mono_us() - t0 >= 20000, "the timeout did not return early");
    CHECK(hal_gpio_wait_edge(&gpio, 0, HAL_EDGE_BOTH, 0, &ev) == HAL_ERR_TIMEOUT, "zero timeout");
    hal_linux_gpio_close(&g);
    CHECK(sim_write(0, "pull", "pull-down") == 0, "back low");
}

static void test_gpio_rising_only_request_and_falling_only_request(void)
{
    hal_linux_gpio g;
    hal_gpio gpio;
    hal_gpio_event ev;
    if (!in_guest() || !gpio_open(&g, &gpio)) {
        return;
    }
    CHECK(sim_write(2, "pull", "pull-down") == 0 && sim_write(3, "pull", "pull-up") == 0,
          "start levels");
    CHECK(hal_gpio_request_input(&gpio, 2, HAL_EDGE_RISING) == HAL_OK, "line 2 rising");
    CHECK(hal_gpio_request_input(&gpio, 3, HAL_EDGE_FALLING) == HAL_OK, "line 3 falling");
    CHECK(hal_gpio_wait_edge(&gpio, 2, HAL_EDGE_FALLING, 1000, &ev) == HAL_ERR_STATE,
          "falling not requested on 2");
    CHECK(sim_write(2, "pull", "pull-up") == 0 && sim_write(2, "pull", "pull-down") == 0 &&
              sim_write(3, "pull", "pull-down") == 0,
          "edges");
    CHECK(hal_gpio_wait_edge(&gpio, 2, HAL_EDGE_RISING, 2000000, &ev) == HAL_OK &&
              ev.edge == HAL_EDGE_RISING,
          "line 2 rising");
    CHECK(hal_gpio_wait_edge(&gpio, 2, HAL_EDGE_RISING, 20000, &ev) == HAL_ERR_TIMEOUT,
          "its falling edge is not reported");
    CHECK(hal_gpio_wait_edge(&gpio, 3, HAL_EDGE_FALLING, 2000000, &ev) == HAL_OK &&
              ev.edge == HAL_EDGE_FALLING,
          "line 3 falling");
    hal_linux_gpio_close(&g);
    CHECK(sim_write(3, "pull", "pull-down") == 0, "back low");
}

static void test_gpio_output_is_seen_by_the_simulator(void)
{
    hal_linux_gpio g;
    hal_gpio gpio;
    uint8_t v = 9;
    if (!in_guest() || !gpio_open(&g, &gpio)) {
        return;
    }
    CHECK(hal_gpio_request_output(&gpio, 1, 1) == HAL_OK, "request reset high");
    CHECK(sim_value(1) == 1, "sim sees 1 (%d)", sim_value(1));
    CHECK(hal_gpio_set(&gpio, 1, 0) == HAL_OK && sim_value(1) == 0, "sim sees 0 (%d)",
          sim_value(1));
    CHECK(hal_gpio_get(&gpio, 1, &v) == HAL_OK && v == 0, "reads back 0");
    CHECK(hal_gpio_set(&gpio, 1, 1) == HAL_OK && sim_value(1) == 1, "sim sees 1 again");
    CHECK(hal_gpio_release(&gpio, 1) == HAL_OK, "release");
    CHECK(hal_gpio_set(&gpio, 1, 0) == HAL_ERR_STATE, "set after release");
    hal_linux_gpio_close(&g);
}

static void test_gpio_request_errors(void)
{
    hal_linux_gpio g;
    hal_linux_gpio g2;
    hal_gpio gpio;
    hal_gpio gpio2;
    hal_gpio_event ev;
    uint8_t v;
    uint32_t i;
    if (!in_guest() || !gpio_open(&g, &gpio)) {
        return;
    }
    CHECK(hal_gpio_request_input(&gpio, 8, HAL_EDGE_NONE) == HAL_ERR_NO_DEVICE,
          "line 8 of 8 lines");
    CHECK(hal_gpio_request_input(&gpio, 4, HAL_EDGE_NONE) == HAL_OK, "line 4 plain input");
    CHECK(hal_gpio_request_input(&gpio, 4, HAL_EDGE_NONE) == HAL_ERR_STATE, "twice");
    CHECK(hal_gpio_wait_edge(&gpio, 4, HAL_EDGE_RISING, 1000, &ev) == HAL_ERR_STATE,
          "no edges requested");
    CHECK(hal_gpio_set(&gpio, 4, 1) == HAL_ERR_STATE, "set an input");
    CHECK(hal_gpio_get(&gpio, 5, &v) == HAL_ERR_STATE, "get unrequested");
    CHECK(hal_gpio_release(&gpio, 5) == HAL_ERR_STATE, "release unrequested");
    CHECK(hal_linux_gpio_open(&g2, gpio_chip(), "hal-check-2", &gpio2) == HAL_OK, "second open");
    CHECK(hal_gpio_request_output(&gpio2, 4, 0) == HAL_ERR_IO, "line busy in another instance");
    hal_linux_gpio_close(&g2);
    for (i = 0; i < 8; i++) {
        if (i != 4) {
            CHECK(hal_gpio_request_input(&gpio, i, HAL_EDGE_NONE) == HAL_OK, "line %u", i);
        }
    }
    hal_linux_gpio_close(&g);
    CHECK(hal_linux_gpio_open(&g, env("CARDAN_GPIO_LABEL", "cardan-sim"), "hal-check", &gpio) ==
              HAL_OK,
          "open by label");
    hal_linux_gpio_close(&g);
    CHECK(hal_linux_gpio_open(&g, "/dev/gpiochip7", "hal-check", &gpio) == HAL_ERR_NO_DEVICE,
          "missing chip");
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_can_open_reports_fd_and_error_active),
        TEST(test_can_sent_frames_reach_a_second_socket),
        TEST(test_can_sent_frames_are_logged_by_candump),
        TEST(test_can_frames_from_cansend_are_received),
        TEST(test_can_filters),
        TEST(test_can_error_frames_set_the_state),
        TEST(test_can_down_up_ends_bus_off),
        TEST(test_can_missing_and_classic_interfaces),
        TEST(test_i2c_stub_takes_the_smbus_path),
        TEST(test_i2c_registers_written_by_the_backend_read_by_i2cget),
        TEST(test_i2c_registers_set_by_i2cset_read_by_the_backend),
        TEST(test_i2c_errors_on_the_stub),
        TEST(test_gpio_edges_reach_wait_edge_with_timestamps),
        TEST(test_gpio_rising_only_request_and_falling_only_request),
        TEST(test_gpio_output_is_seen_by_the_simulator),
        TEST(test_gpio_request_errors),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
