/* SPDX-License-Identifier: MIT */
/**
 * @file flash_store.c
 * @brief Append-only record log over two flash pages with compaction (format: flash_store.h).
 */
#include <stddef.h>
#include <string.h>

#include "flash_store.h"
#include "hal/hal_storage.h"

#define DW           8u
#define REC_MARK     0x52u /* 'R' */
#define KIND_DATA    1u
#define KIND_DELETED 0u

static const uint8_t page_magic[4] = {'C', 'F', 'S', '1'};

static uint16_t get16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static uint32_t get32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

static void put32(uint8_t *p, uint32_t v)
{
    put16(p, (uint16_t)(v & 0xFFFFu));
    put16(p + 2, (uint16_t)(v >> 16));
}

static uint32_t page_base(const flash_store *st, uint32_t page)
{
    return page * st->dev->page_size;
}

/* One record's header as read from flash. */
typedef struct {
    uint16_t key;
    uint16_t len;
    uint8_t kind;
} rec_head;

/* Reads and checks the page header; *ok set when valid. */
static hal_status page_header(const flash_store *st, uint32_t page, int *ok, uint16_t *gen)
{
    uint8_t h[DW];
    hal_status s = st->dev->read(st->dev->ctx, page_base(st, page), h, DW);
    if (s != HAL_OK) {
        return HAL_ERR_IO;
    }
    *gen = get16(h + 4);
    *ok = memcmp(h, page_magic, 4) == 0 && (uint32_t)get16(h + 6) + *gen == 0xFFFFu;
    return HAL_OK;
}

/* Checks the record at off of page: *size = its size when valid, 0 when not. */
static hal_status record_check(const flash_store *st, uint32_t page, uint32_t off, rec_head *rh,
                               uint32_t *size)
{
    uint8_t b[DW];
    uint32_t crc;
    uint32_t n;
    uint32_t i;
    uint32_t base = page_base(st, page);
    *size = 0;
    if (off + 2u * DW > st->dev->page_size) {
        return HAL_OK;
    }
    if (st->dev->read(st->dev->ctx, base + off, b, DW) != HAL_OK) {
        return HAL_ERR_IO;
    }
    rh->key = get16(b + 2);
    rh->len = get16(b + 4);
    rh->kind = b[1];
    if (b[0] != REC_MARK || (rh->kind != KIND_DATA && rh->kind != KIND_DELETED) ||
        (uint32_t)get16(b + 6) + rh->len != 0xFFFFu || rh->len > FLASH_STORE_MAX_LEN ||
        (rh->kind == KIND_DELETED && rh->len != 0u)) {
        return HAL_OK;
    }
    n = FLASH_STORE_RECORD_SIZE((uint32_t)rh->len);
    if (off + n > st->dev->page_size) {
        return HAL_OK;
    }
    crc = hal_crc32(0, b, DW);
    for (i = 0; i < rh->len; i += DW) {
        uint32_t chunk = rh->len - i < DW ? rh->len - i : DW;
        if (st->dev->read(st->dev->ctx, base + off + DW + i, b, DW) != HAL_OK) {
            return HAL_ERR_IO;
        }
        crc = hal_crc32(crc, b, chunk);
    }
    if (st->dev->read(st->dev->ctx, base + off + n - DW, b, DW) != HAL_OK) {
        return HAL_ERR_IO;
    }
    if (get32(b) == crc && ~get32(b + 4) == crc) {
        *size = n;
    }
    return HAL_OK;
}

/* True when bytes [off, end) of page read as erased. */
static hal_status range_erased(const flash_store *st, uint32_t page, uint32_t off, int *erased)
{
    uint8_t b[DW];
    *erased = 1;
    for (; off + DW <= st->dev->page_size; off += DW) {
        uint32_t i;
        if (st->dev->read(st->dev->ctx, page_base(st, page) + off, b, DW) != HAL_OK) {
            return HAL_ERR_IO;
        }
        for (i = 0; i < DW; i++) {
            if (b[i] != 0xFFu) {
                *erased = 0;
                return HAL_OK;
            }
        }
    }
    return HAL_OK;
}

/* Valid prefix of page: *tail after the last valid record, *sealed if the rest is not erased. */
static hal_status page_scan(const flash_store *st, uint32_t page, uint32_t *tail, uint8_t *sealed)
{
    uint32_t off = FLASH_STORE_HEADER_LEN;
    int erased = 0;
    hal_status s;
    for (;;) {
        rec_head rh;
        uint32_t n = 0;
        s = record_check(st, page, off, &rh, &n);
        if (s != HAL_OK) {
            return s;
        }
        if (n == 0u) {
            break;
        }
        off += n;
    }
    s = range_erased(st, page, off, &erased);
    if (s != HAL_OK) {
        return s;
    }
    *tail = off;
    *sealed = (uint8_t)!erased;
    return HAL_OK;
}

/* Generation a is newer than b (serial-number arithmetic on 16 bits). */
static int gen_newer(uint16_t a, uint16_t b)
{
    return a != b && (uint16_t)(a - b) < 0x8000u;
}

hal_status flash_store_mount(flash_store *st, const flash_store_dev *dev)
{
    int ok[2] = {0, 0};
    uint16_t gen[2] = {0, 0};
    uint32_t p;
    if (st == NULL || dev == NULL || dev->read == NULL || dev->program == NULL ||
        dev->erase == NULL || dev->page_size < FLASH_STORE_PAGE_MIN || dev->page_size > 65536u ||
        dev->page_size % DW != 0u) {
        return HAL_ERR_ARG;
    }
    memset(st, 0, sizeof *st);
    st->dev = dev;
    for (p = 0; p < 2u; p++) {
        if (page_header(st, p, &ok[p], &gen[p]) != HAL_OK) {
            return HAL_ERR_IO;
        }
    }
    if (ok[0] || ok[1]) {
        st->valid = 1;
        st->active = (uint8_t)((ok[1] && (!ok[0] || gen_newer(gen[1], gen[0]))) ? 1 : 0);
        st->generation = gen[st->active];
        if (page_scan(st, st->active, &st->tail, &st->sealed) != HAL_OK) {
            return HAL_ERR_IO;
        }
    }
    st->mounted = 1;
    return HAL_OK;
}

/* Offset of the newest record of key in the valid prefix of page (0: none). */
static hal_status find_newest(const flash_store *st, uint32_t page, uint32_t tail, uint16_t key,
                              uint32_t *at, rec_head *out)
{
    uint32_t off = FLASH_STORE_HEADER_LEN;
    *at = 0;
    while (off < tail) {
        rec_head rh;
        uint8_t b[DW];
        if (st->dev->read(st->dev->ctx, page_base(st, page) + off, b, DW) != HAL_OK) {
            return HAL_ERR_IO;
        }
        /* Records before tail were checked by page_scan: the header suffices. */
        rh.key = get16(b + 2);
        rh.len = get16(b + 4);
        rh.kind = b[1];
        if (rh.key == key) {
            *at = off;
            *out = rh;
        }
        off += FLASH_STORE_RECORD_SIZE((uint32_t)rh.len);
    }
    return HAL_OK;
}

hal_status flash_store_read(const flash_store *st, uint16_t key, uint8_t *buf, uint32_t cap,
                            uint32_t *len)
{
    uint32_t at = 0;
    rec_head rh = {0, 0, 0};
    if (st == NULL || !st->mounted || len == NULL || (buf == NULL && cap > 0u)) {
        return HAL_ERR_ARG;
    }
    if (!st->valid) {
        return HAL_ERR_NOT_FOUND;
    }
    if (find_newest(st, st->active, st->tail, key, &at, &rh) != HAL_OK) {
        return HAL_ERR_IO;
    }
    if (at == 0u || rh.kind == KIND_DELETED) {
        return HAL_ERR_NOT_FOUND;
    }
    *len = rh.len;
    if (rh.len > cap) {
        return HAL_ERR_ARG;
    }
    if (rh.len > 0u &&
        st->dev->read(st->dev->ctx, page_base(st, st->active) + at + DW, buf, rh.len) != HAL_OK) {
        return HAL_ERR_IO;
    }
    return HAL_OK;
}

/* Programs one record at off of page: header first, data, CRC last. */
static hal_status record_program(const flash_store *st, uint32_t page, uint32_t off, uint16_t key,
                                 uint8_t kind, const uint8_t *data, uint32_t len)
{
    uint8_t b[DW];
    uint32_t crc;
    uint32_t i;
    uint32_t base = page_base(st, page) + off;
    b[0] = REC_MARK;
    b[1] = kind;
    put16(b + 2, key);
    put16(b + 4, (uint16_t)len);
    put16(b + 6, (uint16_t)(len ^ 0xFFFFu));
    crc = hal_crc32(0, b, DW);
    if (st->dev->program(st->dev->ctx, base, b) != HAL_OK) {
        return HAL_ERR_IO;
    }
    for (i = 0; i < len; i += DW) {
        uint32_t chunk = len - i < DW ? len - i : DW;
        memset(b, 0xFF, DW);
        memcpy(b, data + i, chunk);
        crc = hal_crc32(crc, b, chunk);
        if (st->dev->program(st->dev->ctx, base + DW + i, b) != HAL_OK) {
            return HAL_ERR_IO;
        }
    }
    put32(b, crc);
    put32(b + 4, ~crc);
    return st->dev->program(st->dev->ctx, base + FLASH_STORE_RECORD_SIZE(len) - DW, b) == HAL_OK
               ? HAL_OK
               : HAL_ERR_IO;
}

/* Copies bytes of a record from the active page to the other, double word by double word. */
static hal_status record_copy(const flash_store *st, uint32_t from, uint32_t to, uint32_t n)
{
    uint8_t b[DW];
    uint32_t i;
    uint32_t src = page_base(st, st->active) + from;
    uint32_t dst = page_base(st, st->active ^ 1u) + to;
    for (i = 0; i < n; i += DW) {
        if (st->dev->read(st->dev->ctx, src + i, b, DW) != HAL_OK ||
            st->dev->program(st->dev->ctx, dst + i, b) != HAL_OK) {
            return HAL_ERR_IO;
        }
    }
    return HAL_OK;
}

/*
 * Walks the live records of the active page other than skip_key: without
 * copy only adds their sizes to *bytes; with copy also copies them to the
 * other page (active ^ 1) at offset *bytes on.
 */
static hal_status live_records(const flash_store *st, uint16_t skip_key, int copy, uint32_t *bytes)
{
    uint32_t off = FLASH_STORE_HEADER_LEN;
    if (!st->valid) {
        return HAL_OK;
    }
    while (off < st->tail) {
        uint8_t b[DW];
        uint32_t at = 0;
        uint32_t n;
        rec_head rh;
        rec_head newest = {0, 0, 0};
        if (st->dev->read(st->dev->ctx, page_base(st, st->active) + off, b, DW) != HAL_OK) {
            return HAL_ERR_IO;
        }
        rh.key = get16(b + 2);
        rh.len = get16(b + 4);
        n = FLASH_STORE_RECORD_SIZE((uint32_t)rh.len);
        if (find_newest(st, st->active, st->tail, rh.key, &at, &newest) != HAL_OK) {
            return HAL_ERR_IO;
        }
        if (rh.key != skip_key && at == off && newest.kind == KIND_DATA) {
            if (copy && record_copy(st, off, *bytes, n) != HAL_OK) {
                return HAL_ERR_IO;
            }
            *bytes += n;
        }
        off += n;
    }
    return HAL_OK;
}

/* Moves the live records and the new one (kind, data, len) to the other page. */
static hal_status compact(flash_store *st, uint16_t key, uint8_t kind, const uint8_t *data,
                          uint32_t len)
{
    uint32_t need = FLASH_STORE_HEADER_LEN;
    uint32_t to = st->valid ? st->active ^ 1u : 0u;
    uint32_t off = FLASH_STORE_HEADER_LEN;
    uint16_t gen = st->valid ? (uint16_t)(st->generation + 1u) : 1u;
    uint8_t h[DW];
    if (live_records(st, key, 0, &need) != HAL_OK) {
        return HAL_ERR_IO;
    }
    if (kind == KIND_DATA) {
        need += FLASH_STORE_RECORD_SIZE(len);
    }
    if (need > st->dev->page_size) {
        return HAL_ERR_FULL;
    }
    if (st->dev->erase(st->dev->ctx, to) != HAL_OK) {
        return HAL_ERR_IO;
    }
    if (live_records(st, key, 1, &off) != HAL_OK) { /* to the page active ^ 1 */
        return HAL_ERR_IO;
    }
    if (kind == KIND_DATA) {
        if (record_program(st, to, off, key, kind, data, len) != HAL_OK) {
            return HAL_ERR_IO;
        }
        off += FLASH_STORE_RECORD_SIZE(len);
    }
    memcpy(h, page_magic, 4);
    put16(h + 4, gen);
    put16(h + 6, (uint16_t)(gen ^ 0xFFFFu));
    if (st->dev->program(st->dev->ctx, page_base(st, to), h) != HAL_OK) {
        return HAL_ERR_IO;
    }
    /* The old page stays as it is (older generation) until it is the target of the next
     * compaction: one erase per page switch. */
    st->valid = 1;
    st->active = (uint8_t)to;
    st->generation = gen;
    st->tail = off;
    st->sealed = 0;
    return HAL_OK;
}

/* Appends in place when it fits, else compacts. */
static hal_status store_put(flash_store *st, uint16_t key, uint8_t kind, const uint8_t *data,
                            uint32_t len, flash_store_stats *stats)
{
    uint32_t n = FLASH_STORE_RECORD_SIZE(len);
    hal_status s;
    if (st->valid && !st->sealed && st->tail + n <= st->dev->page_size) {
        s = record_program(st, st->active, st->tail, key, kind, data, len);
        if (s != HAL_OK) {
            st->sealed = 1; /* a partial record may sit at tail now */
            return s;
        }
        st->tail += n;
        if (stats != NULL) {
            stats->appends++;
        }
        return HAL_OK;
    }
    s = compact(st, key, kind, data, len);
    if (s == HAL_OK && stats != NULL) {
        stats->compactions++;
    }
    return s;
}

hal_status flash_store_write(flash_store *st, uint16_t key, const uint8_t *data, uint32_t len,
                             flash_store_stats *stats)
{
    uint8_t cur[DW];
    uint32_t at = 0;
    rec_head rh = {0, 0, 0};
    if (st == NULL || !st->mounted || len > FLASH_STORE_MAX_LEN || (data == NULL && len > 0u)) {
        return HAL_ERR_ARG;
    }
    if (st->valid) {
        if (find_newest(st, st->active, st->tail, key, &at, &rh) != HAL_OK) {
            return HAL_ERR_IO;
        }
        if (at != 0u && rh.kind == KIND_DATA && rh.len == len) {
            /* Compare with the stored value; equal means nothing to program. */
            uint32_t i;
            int same = 1;
            for (i = 0; i < len && same; i += DW) {
                uint32_t chunk = len - i < DW ? len - i : DW;
                if (st->dev->read(st->dev->ctx, page_base(st, st->active) + at + DW + i, cur,
                                  chunk) != HAL_OK) {
                    return HAL_ERR_IO;
                }
                same = memcmp(cur, data + i, chunk) == 0;
            }
            if (same) {
                if (stats != NULL) {
                    stats->unchanged++;
                }
                return HAL_OK;
            }
        }
    }
    return store_put(st, key, KIND_DATA, data, len, stats);
}

hal_status flash_store_erase(flash_store *st, uint16_t key, flash_store_stats *stats)
{
    uint32_t at = 0;
    rec_head rh = {0, 0, 0};
    if (st == NULL || !st->mounted) {
        return HAL_ERR_ARG;
    }
    if (!st->valid) {
        return HAL_ERR_NOT_FOUND;
    }
    if (find_newest(st, st->active, st->tail, key, &at, &rh) != HAL_OK) {
        return HAL_ERR_IO;
    }
    if (at == 0u || rh.kind == KIND_DELETED) {
        return HAL_ERR_NOT_FOUND;
    }
    return store_put(st, key, KIND_DELETED, NULL, 0, stats);
}

/* hal_storage backend: the HAL record (header + CRC + data) is the flash payload. */
static hal_status hal_op_read(void *ctx, uint16_t key, uint8_t *buf, size_t cap, size_t *len)
{
    uint8_t rec[HAL_STORAGE_RECORD_MAX];
    uint32_t n = 0;
    hal_status s = flash_store_read((const flash_store *)ctx, key, rec, sizeof rec, &n);
    if (s == HAL_ERR_ARG) {
        return HAL_ERR_CORRUPT; /* longer than any HAL record */
    }
    if (s != HAL_OK) {
        return s;
    }
    return hal_storage_record_decode(rec, n, key, buf, cap, len);
}

static hal_status hal_op_write(void *ctx, uint16_t key, const uint8_t *data, size_t len)
{
    uint8_t rec[HAL_STORAGE_RECORD_MAX];
    size_t n = 0;
    if (hal_storage_record_encode(key, data, len, rec, sizeof rec, &n) != HAL_OK) {
        return HAL_ERR_ARG;
    }
    return flash_store_write((flash_store *)ctx, key, rec, (uint32_t)n, NULL);
}

static hal_status hal_op_erase(void *ctx, uint16_t key)
{
    return flash_store_erase((flash_store *)ctx, key, NULL);
}

static const struct hal_storage_ops flash_store_hal_ops = {hal_op_read, hal_op_write, hal_op_erase};

hal_status flash_store_hal(flash_store *st, hal_storage *out)
{
    if (st == NULL || out == NULL || !st->mounted) {
        return HAL_ERR_ARG;
    }
    out->ops = &flash_store_hal_ops;
    out->ctx = st;
    return HAL_OK;
}
