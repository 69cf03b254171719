/* SPDX-License-Identifier: MIT */
/**
 * @file test_dump_log.c
 * @brief candump log line parser and writer (tools/dump_log.c).
 *
 * References are hand-written lines in can-utils' log format (`candump -l` writes them,
 * `canplayer` reads them) with their fields decoded by hand; every error code has a case,
 * and every prefix of a valid line is rejected or parses to a shorter frame, never crashes.
 */
#include <string.h>

#include "dump_log.h"
#include "testlib.h"

static dump_log_status parse(const char *s, dump_log_line *l)
{
    return dump_log_parse(s, strlen(s), l);
}

static void test_classic(void)
{
    dump_log_line l;
    CHECK(parse("(1700000000.123456) can0 181#0A1B2C3D4E5F6071\n", &l) == DUMP_LOG_OK, "parse");
    CHECK(l.t_us == 1700000000123456LL, "time %lld", (long long)l.t_us);
    CHECK(strcmp(l.iface, "can0") == 0, "iface %s", l.iface);
    CHECK(l.frame.id == 0x181 && l.frame.flags == 0 && l.frame.len == 8, "id %x flags %u len %u",
          (unsigned)l.frame.id, l.frame.flags, l.frame.len);
    static const unsigned char want[8] = {0x0A, 0x1B, 0x2C, 0x3D, 0x4E, 0x5F, 0x60, 0x71};
    CHECK(memcmp(l.frame.data, want, 8) == 0, "data");
    /* CRLF, lower-case hex, zero-length data, leading blanks */
    CHECK(parse("  (0.000001) vcan0 7ff#ab\r\n", &l) == DUMP_LOG_OK && l.t_us == 1 &&
              l.frame.id == 0x7FF && l.frame.len == 1 && l.frame.data[0] == 0xAB,
          "crlf / lower case");
    CHECK(parse("(5.000000) can1 123#", &l) == DUMP_LOG_OK && l.frame.len == 0, "empty data");
    CHECK(parse("(5.000000) can1 12345678#11", &l) == DUMP_LOG_OK &&
              l.frame.flags == CANP_FRAME_EXT && l.frame.id == 0x12345678,
          "extended");
    CHECK(parse("(5.000000) can1 20000004#0000000000000000", &l) == DUMP_LOG_OK &&
              l.frame.id == 0x20000004,
          "error frame id");
    CHECK(parse("(5.000000) can1 181#R", &l) == DUMP_LOG_OK && l.frame.flags == CANP_FRAME_RTR &&
              l.frame.len == 0,
          "rtr");
    CHECK(parse("(5.000000) can1 181#R8", &l) == DUMP_LOG_OK && l.frame.len == 8, "rtr dlc");
    CHECK(parse("(5.000000) can1 181#11.22.33", &l) == DUMP_LOG_OK && l.frame.len == 3 &&
              l.frame.data[2] == 0x33,
          "dot separators");
    CHECK(parse("", &l) == DUMP_LOG_SKIP && parse(" \r\n", &l) == DUMP_LOG_SKIP &&
              parse("# comment", &l) == DUMP_LOG_SKIP,
          "skip");
}

/* Appends s to the string in buf (size bytes), checking that it fits. */
static void append(char *buf, size_t size, const char *s)
{
    const size_t len = strlen(buf);
    const int n = snprintf(buf + len, size - len, "%s", s);
    CHECK(n >= 0 && (size_t)n < size - len, "'%s' fits after %zu bytes", s, len);
}

static void test_fd(void)
{
    dump_log_line l;
    CHECK(parse("(1.500000) can0 181##10102030405060708", &l) == DUMP_LOG_OK &&
              l.frame.flags == CANP_FRAME_FD && l.fd_flags == 1 && l.frame.len == 8 &&
              l.frame.data[7] == 0x08,
          "fd 8");
    char buf[200] = "(1.500000) can0 181##0";
    for (int i = 0; i < 12; i++) {
        append(buf, sizeof buf, "AA");
    }
    CHECK(parse(buf, &l) == DUMP_LOG_OK && l.frame.len == 12, "fd 12");
    append(buf, sizeof buf, "BB");
    CHECK(parse(buf, &l) == DUMP_LOG_ERR_LEN, "fd 13 is not an FD length");
    char big[300] = "(1.500000) can0 181##0";
    for (int i = 0; i < 65; i++) {
        append(big, sizeof big, "CC");
    }
    CHECK(parse(big, &l) == DUMP_LOG_ERR_LEN, "fd 65");
    CHECK(parse("(1.500000) can0 181##", &l) == DUMP_LOG_ERR_DATA, "fd without flags");
}

static void test_errors(void)
{
    static const struct {
        const char *s;
        dump_log_status want;
    } cases[] = {
        {"1.000000 can0 181#00", DUMP_LOG_ERR_TIME},
        {"(1.00000) can0 181#00", DUMP_LOG_ERR_TIME},
        {"(1.0000000) can0 181#00", DUMP_LOG_ERR_TIME},
        {"(.000000) can0 181#00", DUMP_LOG_ERR_TIME},
        {"(1x000000) can0 181#00", DUMP_LOG_ERR_TIME},
        {"(1234567890123.000000) can0 181#00", DUMP_LOG_ERR_TIME},
        {"(1.000000", DUMP_LOG_ERR_TIME},
        {"(1.000000)can0 181#00", DUMP_LOG_ERR_IFACE},
        {"(1.000000) ", DUMP_LOG_ERR_IFACE},
        {"(1.000000) abcdefghijklmnop 181#00", DUMP_LOG_ERR_IFACE},
        {"(1.000000) can0", DUMP_LOG_ERR_ID},
        {"(1.000000) can0 18#00", DUMP_LOG_ERR_ID},
        {"(1.000000) can0 1811#00", DUMP_LOG_ERR_ID},
        {"(1.000000) can0 800#00", DUMP_LOG_ERR_ID},
        {"(1.000000) can0 123456789#00", DUMP_LOG_ERR_ID},
        {"(1.000000) can0 40000000#00", DUMP_LOG_ERR_ID},
        {"(1.000000) can0 18G#00", DUMP_LOG_ERR_ID},
        {"(1.000000) can0 181", DUMP_LOG_ERR_SEP},
        {"(1.000000) can0 181#0", DUMP_LOG_ERR_DATA},
        {"(1.000000) can0 181#0G", DUMP_LOG_ERR_DATA},
        {"(1.000000) can0 181#XY", DUMP_LOG_ERR_DATA},
        {"(1.000000) can0 181#001122334455667788", DUMP_LOG_ERR_LEN},
        {"(1.000000) can0 181#00 extra", DUMP_LOG_ERR_TRAIL},
        {"(1.000000) can0 181#0011_E", DUMP_LOG_ERR_TRAIL},
        {"(1.000000) can0 181#R9", DUMP_LOG_ERR_TRAIL},
    };
    for (size_t i = 0; i < TEST_COUNT(cases); i++) {
        dump_log_line l;
        dump_log_status st = parse(cases[i].s, &l);
        CHECK(st == cases[i].want, "'%s': %d (%s), want %d", cases[i].s, (int)st,
              dump_log_strerror(st), (int)cases[i].want);
        CHECK(strlen(dump_log_strerror(st)) > 0, "message");
    }
    /* a NUL byte inside the data */
    const char nul[] = "(1.000000) can0 181#00\0"
                       "11";
    dump_log_line l;
    CHECK(dump_log_parse(nul, sizeof nul - 1, &l) == DUMP_LOG_ERR_DATA, "NUL in the data");
    CHECK(dump_log_parse(NULL, 0, &l) == DUMP_LOG_ERR_ARG &&
              dump_log_parse("x", 1, NULL) == DUMP_LOG_ERR_ARG,
          "NULL");
    /* every prefix of a valid line: an error, or a frame with fewer bytes (cut at a pair) */
    const char *good = "(1700000000.123456) can0 181#0A1B2C3D4E5F6071";
    size_t n = strlen(good);
    for (size_t k = 0; k < n; k++) {
        dump_log_status st = dump_log_parse(good, k, &l);
        size_t hash = strlen("(1700000000.123456) can0 181#");
        int ok_prefix = k >= hash && (k - hash) % 2 == 0;
        CHECK(ok_prefix ? (st == DUMP_LOG_OK && l.frame.len == (k - hash) / 2)
                        : (st < 0 || st == DUMP_LOG_SKIP),
              "prefix %zu: %d", k, (int)st);
    }
}

static void test_format_round_trip(void)
{
    canp_frame f;
    memset(&f, 0, sizeof f);
    f.id = 0x281;
    f.len = 8;
    for (int i = 0; i < 8; i++) {
        f.data[i] = (uint8_t)(0x11 * i);
    }
    char buf[200];
    size_t n = dump_log_format(1234567, "vcan0", &f, buf, sizeof buf);
    CHECK(n > 0 && strcmp(buf, "(1.234567) vcan0 281#0011223344556677\n") == 0, "format '%s'", buf);
    dump_log_line l;
    CHECK(dump_log_parse(buf, n, &l) == DUMP_LOG_OK && l.t_us == 1234567 && l.frame.id == 0x281 &&
              memcmp(l.frame.data, f.data, 8) == 0,
          "round trip");
    f.flags = CANP_FRAME_FD;
    (void)dump_log_format(0, "can0", &f, buf, sizeof buf);
    CHECK(strcmp(buf, "(0.000000) can0 281##00011223344556677\n") == 0, "fd '%s'", buf);
    f.flags = CANP_FRAME_EXT | CANP_FRAME_RTR;
    f.id = 0x1ABCDEF;
    (void)dump_log_format(0, "can0", &f, buf, sizeof buf);
    CHECK(strcmp(buf, "(0.000000) can0 01ABCDEF#R8\n") == 0, "ext rtr '%s'", buf);
    f.flags = 0;
    f.len = 9;
    CHECK(dump_log_format(0, "can0", &f, buf, sizeof buf) == 0, "classic 9 bytes");
    f.len = 8;
    CHECK(dump_log_format(0, "can0", &f, buf, 100) == 0, "small buffer");
    CHECK(dump_log_format(-1, "can0", &f, buf, sizeof buf) == 0, "negative time");
    CHECK(dump_log_format(0, "abcdefghijklmnop", &f, buf, sizeof buf) == 0, "long iface");
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_classic),
        TEST(test_fd),
        TEST(test_errors),
        TEST(test_format_round_trip),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
