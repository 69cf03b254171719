/* SPDX-License-Identifier: MIT */
/**
 * @file test_cli_rows.c
 * @brief Tests of the CLI row parser (tools/cli_rows.c): syntax, every error and its message.
 *
 * References are C literals (converted by the compiler, not by strtod at run
 * time) and hand-written expected messages.
 */
#include "cli_rows.h"
#include "testlib.h"

#include <math.h>

/* Parses a NUL-terminated line. */
static cli_row_status parse(const char *line, double *v, size_t n, cli_row_error *e)
{
    return cli_row_parse(line, strlen(line), v, n, e);
}

/* Checks that line parses into the n values want. */
static void check_values(const char *line, const double *want, size_t n)
{
    double v[20];
    cli_row_error e;
    const cli_row_status st = parse(line, v, n, &e);
    CHECK(st == CLI_ROW_OK, "'%s': status %d", line, (int)st);
    if (st != CLI_ROW_OK) {
        return;
    }
    for (size_t i = 0; i < n; i++) {
        CHECK(v[i] == want[i], "'%s' field %zu: %.17g, want %.17g", line, i + 1, v[i], want[i]);
    }
}

/* Checks the status and message of a bad line. */
static void check_error(const char *line, size_t len, size_t n, cli_row_status want_st,
                        const char *want_msg)
{
    double v[20];
    cli_row_error e;
    const cli_row_status st = cli_row_parse(line, len, v, n, &e);
    CHECK(st == want_st, "status %d, want %d", (int)st, (int)want_st);
    char msg[256];
    cli_row_describe(st, &e, n, msg, sizeof msg);
    CHECK(strcmp(msg, want_msg) == 0, "message '%s', want '%s'", msg, want_msg);
}

static void test_separators(void)
{
    const double w[4] = {1.0, -2.5, 0.125, 3.0};
    check_values("1,-2.5,0.125,3", w, 4);
    check_values("1 -2.5 0.125 3", w, 4);
    check_values("1\t-2.5\t0.125\t3\n", w, 4);
    check_values("  1 ,  -2.5,0.125 ,3  \r\n", w, 4);
    check_values("1, -2.5\t0.125 ,\t3", w, 4);
    check_values("+1e0 -25e-1 0x1p-3 0x1.8p1", w, 4);
    const double one[1] = {42.0};
    check_values("42", one, 1);
    check_values("\t42\f\v", one, 1);
}

static void test_exact_values(void)
{
    /* strtod is correctly rounded: equal to the compiler's conversion */
    const double w[3] = {0.1, 1e-300, -0.70710678118654757};
    check_values("0.1,1e-300,-0.70710678118654757", w, 3);
    /* underflow: a subnormal and zero are accepted */
    double v[2];
    cli_row_error e;
    CHECK(parse("4e-320 1e-400", v, 2, &e) == CLI_ROW_OK, "underflow rejected");
    CHECK(v[0] == 4e-320 && v[1] == 0.0, "underflow values %g %g", v[0], v[1]);
    /* -0 stays -0 (the parser does not alter values) */
    CHECK(parse("-0 0", v, 2, &e) == CLI_ROW_OK && signbit(v[0]) && !signbit(v[1]), "-0");
}

static void test_skipped(void)
{
    static const char *const lines[] = {"",          "\n",        "   \t\r\n", "#",
                                        "# 1 2 3\n", "   # x, y", "\t#"};
    for (size_t i = 0; i < TEST_COUNT(lines); i++) {
        double v[3];
        cli_row_error e;
        CHECK(parse(lines[i], v, 3, &e) == CLI_ROW_SKIP, "line %zu not skipped", i);
    }
}

static void test_nul(void)
{
    static const char line[] = "1 2\0 3\n";
    check_error(line, sizeof line - 1, 3, CLI_ROW_ERR_NUL, "line contains a NUL byte (column 4)");
    static const char first[] = "\0";
    check_error(first, 1, 3, CLI_ROW_ERR_NUL, "line contains a NUL byte (column 1)");
}

static void test_empty_fields(void)
{
    check_error(",1,2", 4, 3, CLI_ROW_ERR_EMPTY, "field 1 is empty");
    check_error("1,,2", 4, 3, CLI_ROW_ERR_EMPTY, "field 2 is empty");
    check_error("1, ,2", 5, 3, CLI_ROW_ERR_EMPTY, "field 2 is empty");
    check_error("1,2,3,", 6, 3, CLI_ROW_ERR_EMPTY, "field 4 is empty");
    check_error("1 2 3 ,  \n", 10, 3, CLI_ROW_ERR_EMPTY, "field 4 is empty");
}

static void test_count(void)
{
    check_error("1 2", 3, 3, CLI_ROW_ERR_COUNT, "expected 3 fields, found 2");
    check_error("1 2 3 4 5", 9, 3, CLI_ROW_ERR_COUNT, "expected 3 fields, found 5");
    check_error("1,0,0,0,1,0,0,0", 15, 9, CLI_ROW_ERR_COUNT, "expected 9 fields, found 8");
    /* the count is reported before a bad number */
    check_error("x 2", 3, 3, CLI_ROW_ERR_COUNT, "expected 3 fields, found 2");
}

static void test_not_numbers(void)
{
    check_error("1 x 3", 5, 3, CLI_ROW_ERR_NUMBER, "field 2 is not a number: 'x'");
    check_error("1 2 3x", 6, 3, CLI_ROW_ERR_NUMBER, "field 3 is not a number: '3x'");
    check_error("0x 2 3", 6, 3, CLI_ROW_ERR_NUMBER, "field 1 is not a number: '0x'");
    check_error("1e 2 3", 6, 3, CLI_ROW_ERR_NUMBER, "field 1 is not a number: '1e'");
    check_error("--1 2 3", 7, 3, CLI_ROW_ERR_NUMBER, "field 1 is not a number: '--1'");
    check_error("1 2 #3", 6, 3, CLI_ROW_ERR_NUMBER, "field 3 is not a number: '#3'");
    check_error("1;2 3 4", 7, 3, CLI_ROW_ERR_NUMBER, "field 1 is not a number: '1;2'");
    check_error("t11,t12,t13", 11, 3, CLI_ROW_ERR_NUMBER, "field 1 is not a number: 't11'");
    check_error("nan(1) 2 3", 10, 3, CLI_ROW_ERR_NONFINITE, "field 1 is not finite: 'nan(1)'");
    /* the first bad field is the one named */
    check_error("1 a b", 5, 3, CLI_ROW_ERR_NUMBER, "field 2 is not a number: 'a'");
    /* non-printable bytes are escaped */
    check_error("1 2 \x01\xff", 6, 3, CLI_ROW_ERR_NUMBER, "field 3 is not a number: '\\x01\\xff'");
}

static void test_nonfinite_and_range(void)
{
    check_error("nan 2 3", 7, 3, CLI_ROW_ERR_NONFINITE, "field 1 is not finite: 'nan'");
    check_error("1 -NaN 3", 8, 3, CLI_ROW_ERR_NONFINITE, "field 2 is not finite: '-NaN'");
    check_error("1 2 inf", 7, 3, CLI_ROW_ERR_NONFINITE, "field 3 is not finite: 'inf'");
    check_error("1 2 -Infinity", 13, 3, CLI_ROW_ERR_NONFINITE,
                "field 3 is not finite: '-Infinity'");
    check_error("1e400 2 3", 9, 3, CLI_ROW_ERR_RANGE, "field 1 is out of range: '1e400'");
    check_error("1 -1e400 3", 10, 3, CLI_ROW_ERR_RANGE, "field 2 is out of range: '-1e400'");
    check_error("1 2 0x1p1024", 12, 3, CLI_ROW_ERR_RANGE, "field 3 is out of range: '0x1p1024'");
}

#define LONG_TAIL 64 /* bytes after the padding of test_long_lines's line */

/* Writes tail (with its NUL) after the pad bytes of a line of pad + LONG_TAIL bytes. */
static void put_tail(char *line, size_t pad, const char *tail)
{
    const int n = snprintf(line + pad, LONG_TAIL, "%s", tail);
    CHECK(n >= 0 && (size_t)n < LONG_TAIL, "tail '%s' fits", tail);
}

static void test_long_lines(void)
{
    /* 1 MB of white space before the fields, no limit on line length */
    const size_t pad = (size_t)1 << 20;
    char *line = malloc(pad + LONG_TAIL);
    CHECK(line != NULL, "malloc");
    if (line == NULL) {
        return;
    }
    memset(line, ' ', pad);
    put_tail(line, pad, "1,2, 3\n");
    double v[3];
    cli_row_error e;
    CHECK(cli_row_parse(line, strlen(line), v, 3, &e) == CLI_ROW_OK, "padded line");
    CHECK(v[0] == 1.0 && v[1] == 2.0 && v[2] == 3.0, "padded values");
    /* a 1 MB number: "1." then zeros then "1" is 1 to double precision */
    memset(line, '0', pad);
    line[0] = '1';
    line[1] = '.';
    put_tail(line, pad, "1 2 3");
    CHECK(cli_row_parse(line, strlen(line), v, 3, &e) == CLI_ROW_OK && v[0] == 1.0, "long number");
    /* a 1 MB bad field: its text is cut in the message */
    memset(line, 'a', pad);
    put_tail(line, pad, " 2 3");
    check_error(line, strlen(line), 3, CLI_ROW_ERR_NUMBER,
                "field 1 is not a number: 'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa...'");
    CHECK(cli_row_parse(line, strlen(line), v, 3, &e) == CLI_ROW_ERR_NUMBER && e.text_len == pad,
          "text length %zu", e.text_len);
    free(line);
}

static void test_describe_truncates(void)
{
    cli_row_error e = {.field = 7, .text = "abc", .text_len = 3};
    char small[12];
    cli_row_describe(CLI_ROW_ERR_NUMBER, &e, 9, small, sizeof small);
    CHECK(strcmp(small, "field 7 is ") == 0, "truncated '%s'", small);
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_separators),   TEST(test_exact_values),
        TEST(test_skipped),      TEST(test_nul),
        TEST(test_empty_fields), TEST(test_count),
        TEST(test_not_numbers),  TEST(test_nonfinite_and_range),
        TEST(test_long_lines),   TEST(test_describe_truncates),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
