/* SPDX-License-Identifier: MIT */
/**
 * @file test_mcu_image.c
 * @brief The STM32 node images of make firmware: vector tables (ARMv7-M/ARMv6-M B1.5) with the
 * board's handlers at the reference manuals' positions, load address, budgets, and what the
 * linker kept: the node loop in both images, no float code in the fixed-only G0B1 image.
 *
 * Reads $(BUILD)/firmware/node_<part>.bin, .hex and .map (MCU_FW_DIR, set by
 * hal/mcu/mcu.mk).  Without the images (no cross compiler) every case
 * prints SKIP.
 */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "testlib.h"

#ifndef MCU_FW_DIR
#define MCU_FW_DIR "build/firmware"
#endif

#define FLASH_BASE   0x08000000u
#define RAM_TOP      (0x20000000u + 12u * 1024u) /* the RAM budget region's end */
#define FLASH_BUDGET (48u * 1024u)

static uint8_t image[64 * 1024];

/* Loads the binary of part; returns its size, 0 when missing (the case is skipped). */
static size_t load(const char *part)
{
    char path[256];
    snprintf(path, sizeof path, "%s/node_%s.bin", MCU_FW_DIR, part);
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        char why[320];
        snprintf(why, sizeof why, "%s missing (make firmware needs arm-none-eabi-gcc)", path);
        test_skip(why);
        return 0;
    }
    size_t n = fread(image, 1, sizeof image, f);
    fclose(f);
    return n;
}

static uint32_t word(size_t i)
{
    const uint8_t *p = image + 4 * i;
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static int is_code(uint32_t v, size_t n)
{
    return (v & 1u) == 1u && v >= FLASH_BASE && v < FLASH_BASE + n; /* Thumb bit set */
}

/* The board's handlers sit where the reference manual puts their interrupts, every other
 * device vector on the default handler (the one of HardFault). */
static void check_handlers(const char *part, size_t irqs, size_t exti, size_t fdcan)
{
    const uint32_t dflt = word(3);                             /* HardFault: the default handler */
    const size_t mine[4] = {2u, 15u, 16u + exti, 16u + fdcan}; /* NMI, SysTick, EXTI, FDCAN */
    for (size_t i = 0; i < 4; i++) {
        CHECK(word(mine[i]) != dflt, "%s: vector %zu on the default handler", part, mine[i]);
        for (size_t j = 0; j < i; j++) {
            CHECK(word(mine[i]) != word(mine[j]), "%s: vectors %zu and %zu share a handler", part,
                  mine[i], mine[j]);
        }
    }
    size_t other = 0;
    for (size_t i = 16; i < 16 + irqs; i++) {
        other += i != 16u + exti && i != 16u + fdcan && word(i) != dflt;
    }
    CHECK(other == 0, "%s: %zu device vectors off the default handler", part, other);
}

/* Checks the vector table of part; returns the image size (0: skipped). */
static size_t check_part(const char *part, size_t irqs, int armv7m)
{
    size_t n = load(part);
    if (n == 0) {
        return 0;
    }
    CHECK(n <= FLASH_BUDGET, "%s: %zu bytes over the 48 KiB budget", part, n);
    CHECK(n >= 4 * (16 + irqs), "%s: %zu bytes, shorter than its vector table", part, n);
    CHECK(word(0) == RAM_TOP, "%s: initial SP 0x%08X", part, word(0));
    CHECK(is_code(word(1), n), "%s: reset vector 0x%08X", part, word(1));
    CHECK(is_code(word(2), n) && is_code(word(3), n), "%s: NMI/HardFault", part);
    for (size_t i = 4; i <= 6; i++) { /* MemManage, BusFault, UsageFault: ARMv7-M only */
        CHECK(armv7m ? is_code(word(i), n) : word(i) == 0u, "%s: vector %zu 0x%08X", part, i,
              word(i));
    }
    for (size_t i = 7; i <= 10; i++) {
        CHECK(word(i) == 0u, "%s: reserved vector %zu 0x%08X", part, i, word(i));
    }
    CHECK(is_code(word(11), n), "%s: SVCall", part);
    CHECK(armv7m ? is_code(word(12), n) : word(12) == 0u, "%s: DebugMonitor", part);
    CHECK(word(13) == 0u, "%s: reserved vector 13", part);
    CHECK(is_code(word(14), n) && is_code(word(15), n), "%s: PendSV/SysTick", part);
    size_t bad = 0;
    for (size_t i = 16; i < 16 + irqs; i++) {
        bad += !is_code(word(i), n);
    }
    CHECK(bad == 0, "%s: %zu of %zu device vectors not code", part, bad, irqs);
    /* The table ends where the part's interrupts end: the next word is code, not a vector
     * to the default handler (all device vectors point there). */
    CHECK(word(16 + irqs) != word(16), "%s: table longer than %zu device vectors", part, irqs);
    test_figure(part, "image %zu bytes of flash, %zu device vectors", n, irqs);
    return n;
}

static void test_g4_vectors(void)
{
    if (check_part("g4", 102, 1) > 0) {   /* RM0440 vector table: 102 device interrupts */
        check_handlers("g4", 102, 6, 21); /* RM0440: EXTI0 at 6, FDCAN1_IT0 at 21 */
    }
}

static void test_g0_vectors(void)
{
    if (check_part("g0", 32, 0) > 0) {   /* RM0444 vector table: 32 device interrupts */
        check_handlers("g0", 32, 5, 21); /* RM0444: EXTI0_1 at 5, TIM16_FDCAN_IT0 at 21 */
    }
}

static void test_hex_load_address(void)
{
    static const char *parts[] = {"g4", "g0"};
    for (size_t p = 0; p < 2; p++) {
        char path[256];
        char line[128];
        snprintf(path, sizeof path, "%s/node_%s.hex", MCU_FW_DIR, parts[p]);
        FILE *f = fopen(path, "r");
        if (f == NULL) {
            test_skip("hex image missing (make firmware needs arm-none-eabi-gcc)");
            return;
        }
        /* Intel HEX: an extended linear address record for 0x0800 comes first. */
        int ok = fgets(line, sizeof line, f) != NULL && strncmp(line, ":020000040800F2", 15) == 0;
        fclose(f);
        CHECK(ok, "%s: first record %s, expected :020000040800F2", parts[p], line);
    }
}

/* Reads the linked part of node_<part>.map (after "Linker script and memory map": the
 * discarded sections come before it) into map_text; 0 when missing (the case is skipped). */
static char map_text[1 << 20];

static size_t load_map(const char *part)
{
    char path[256];
    snprintf(path, sizeof path, "%s/node_%s.map", MCU_FW_DIR, part);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        test_skip("map file missing (make firmware needs arm-none-eabi-gcc)");
        return 0;
    }
    size_t n = fread(map_text, 1, sizeof map_text - 1, f);
    fclose(f);
    map_text[n] = '\0';
    const char *linked = strstr(map_text, "Linker script and memory map");
    if (linked == NULL) {
        CHECK(0, "%s: no memory map in %s", part, path);
        return 0;
    }
    memmove(map_text, linked, strlen(linked) + 1);
    return strlen(map_text);
}

/* 1 when the map keeps the input section ".text.<fn>" (a function the image links). */
static int map_has_function(const char *fn)
{
    char pat[128];
    snprintf(pat, sizeof pat, "\n .text.%s", fn);
    const size_t len = strlen(pat);
    for (const char *p = strstr(map_text, pat); p != NULL; p = strstr(p + 1, pat)) {
        if (p[len] == ' ' || p[len] == '\n') {
            return 1;
        }
    }
    return 0;
}

/* libgcc's soft-float members (_arm_addsubdf3.o, _arm_mulsf3.o, _arm_fixsfsi.o, ...) linked. */
static int map_soft_float_members(char *names, size_t size)
{
    int found = 0;
    names[0] = '\0';
    for (const char *p = strstr(map_text, "libgcc.a(_arm_"); p != NULL;
         p = strstr(p + 1, "libgcc.a(_arm_")) {
        const char *end = strchr(p, ')');
        if (end == NULL) {
            break;
        }
        const size_t len = (size_t)(end - p);
        char member[64];
        snprintf(member, sizeof member, "%.*s", (int)(len < 63 ? len : 63), p);
        if ((strstr(member, "sf") != NULL || strstr(member, "df") != NULL) &&
            strstr(names, member) == NULL) {
            found++;
            const size_t used = strlen(names);
            if (used + strlen(member) + 2 < size) { /* a name that does not fit is left out */
                (void)snprintf(names + used, size - used, "%s ", member);
            }
        }
    }
    return found;
}

static const char *const loop_functions[] = {
    "node_init",        "node_step",          "node_handle_frame",
    "node_load_config", "canp_parse_command", "canp_encode_status",
    "canp_encode_ack",  "canp_encode_angles", "canp_encode_quat_i32",
};

/* Both images link the node loop (commands, STATUS, stored configuration, QUAT); the G474 has
 * the float path (float QUAT encoder, float kernel and libgcc's double helpers for the angle
 * rounding), the G0B1 none of it. */
static void test_images_link_the_node_loop(void)
{
    static const char *parts[] = {"g4", "g0"};
    char names[512];
    for (size_t p = 0; p < 2; p++) {
        if (load_map(parts[p]) == 0) {
            return;
        }
        for (size_t i = 0; i < TEST_COUNT(loop_functions); i++) {
            CHECK(map_has_function(loop_functions[i]), "%s: %s not linked", parts[p],
                  loop_functions[i]);
        }
        const int fl = map_soft_float_members(names, sizeof names);
        const int fenc = map_has_function("canp_encode_quat");
        const int fkern = map_has_function("cardan_angles_from_quat_f");
        if (p == 0) {
            CHECK(fenc && fkern && fl > 0,
                  "g4: float path missing (encoder %d kernel %d libgcc %d)", fenc, fkern, fl);
        } else {
            CHECK(!fenc && !fkern && fl == 0, "g0: float code linked: encoder %d kernel %d %s",
                  fenc, fkern, names);
        }
        test_figure(parts[p],
                    "node loop linked; float QUAT encoder %d, float extraction %d, %d "
                    "soft-float libgcc members",
                    fenc, fkern, fl);
    }
}

int main(int argc, char **argv)
{
    static const test_case cases[] = {
        TEST(test_g4_vectors),
        TEST(test_g0_vectors),
        TEST(test_hex_load_address),
        TEST(test_images_link_the_node_loop),
    };
    return test_run(cases, TEST_COUNT(cases), argc, argv);
}
