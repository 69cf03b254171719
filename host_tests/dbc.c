/* SPDX-License-Identifier: MIT */
/**
 * @file dbc.c
 * @brief Independent DBC reader for tests (see dbc.h).  Written from the DBC format
 *        description only; shares no code or tables with the firmware.
 */
#include "dbc.h"

#include <ctype.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void set_err(char *err, size_t errlen, int line, const char *fmt, ...)
{
    if (err == NULL || errlen == 0) {
        return;
    }
    int n = snprintf(err, errlen, "line %d: ", line);
    if (n < 0 || (size_t)n >= errlen) {
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err + n, errlen - (size_t)n, fmt, ap);
    va_end(ap);
}

static const char *skip_ws(const char *p)
{
    while (*p == ' ' || *p == '\t' || *p == '\r') {
        p++;
    }
    return p;
}

/* Reads an identifier [A-Za-z0-9_]+ into out; returns the position after it or NULL. */
static const char *read_ident(const char *p, char *out, size_t outlen)
{
    p = skip_ws(p);
    size_t n = 0;
    while (isalnum((unsigned char)*p) || *p == '_') {
        if (n + 1 < outlen) {
            out[n++] = *p;
        }
        p++;
    }
    out[n] = '\0';
    return n > 0 ? p : NULL;
}

static const char *expect(const char *p, char c)
{
    p = skip_ws(p);
    return *p == c ? p + 1 : NULL;
}

static const char *read_double(const char *p, double *v)
{
    p = skip_ws(p);
    char *end;
    *v = strtod(p, &end);
    return end == p ? NULL : end;
}

static const char *read_long(const char *p, long *v)
{
    p = skip_ws(p);
    char *end;
    *v = strtol(p, &end, 10);
    return end == p ? NULL : end;
}

/* Reads a quoted string (no escapes in DBC except none); returns position after it. */
static const char *read_string(const char *p, char *out, size_t outlen)
{
    p = skip_ws(p);
    if (*p != '"') {
        return NULL;
    }
    p++;
    size_t n = 0;
    while (*p != '\0' && *p != '"') {
        if (n + 1 < outlen) {
            out[n++] = *p;
        }
        p++;
    }
    if (out != NULL && outlen > 0) {
        out[n] = '\0';
    }
    return *p == '"' ? p + 1 : NULL;
}

static dbc_message *find_mut(dbc_db *db, uint32_t raw_id)
{
    uint32_t id = raw_id & 0x7FFFFFFFu;
    int ext = (raw_id & 0x80000000u) != 0u;
    for (int i = 0; i < db->n_msg; i++) {
        if (db->msg[i].id == id && db->msg[i].extended == ext) {
            return &db->msg[i];
        }
    }
    return NULL;
}

static dbc_signal *sig_find_mut(dbc_message *m, const char *name)
{
    for (int i = 0; i < m->n_sig; i++) {
        if (strcmp(m->sig[i].name, name) == 0) {
            return &m->sig[i];
        }
    }
    return NULL;
}

/* BO_ <id> <name>: <dlc> <sender> */
static int parse_bo(const char *p, dbc_db *db, int line, char *err, size_t errlen)
{
    double idv;
    dbc_message m;
    memset(&m, 0, sizeof(m));
    long dlc;
    if ((p = read_double(p, &idv)) == NULL || (p = read_ident(p, m.name, sizeof(m.name))) == NULL ||
        (p = expect(p, ':')) == NULL || (p = read_long(p, &dlc)) == NULL ||
        read_ident(p, m.sender, sizeof(m.sender)) == NULL) {
        set_err(err, errlen, line, "malformed BO_");
        return -1;
    }
    uint32_t raw = (uint32_t)idv;
    m.id = raw & 0x7FFFFFFFu;
    m.extended = (raw & 0x80000000u) != 0u;
    m.dlc = (int)dlc;
    if (find_mut(db, raw) != NULL) {
        set_err(err, errlen, line, "duplicate message id %u", (unsigned)m.id);
        return -1;
    }
    dbc_message *nm = realloc(db->msg, sizeof(dbc_message) * (size_t)(db->n_msg + 1));
    if (nm == NULL) {
        set_err(err, errlen, line, "out of memory");
        return -1;
    }
    db->msg = nm;
    db->msg[db->n_msg++] = m;
    return 0;
}

/* SG_ <name> [M|mN] : <start>|<len>@<order><sign> (<factor>,<offset>) [<min>|<max>] "<unit>" rx */
static int parse_sg(const char *p, dbc_db *db, int line, char *err, size_t errlen)
{
    if (db->n_msg == 0) {
        set_err(err, errlen, line, "SG_ outside a message");
        return -1;
    }
    dbc_message *m = &db->msg[db->n_msg - 1];
    dbc_signal s;
    memset(&s, 0, sizeof(s));
    if ((p = read_ident(p, s.name, sizeof(s.name))) == NULL) {
        set_err(err, errlen, line, "SG_ without name");
        return -1;
    }
    p = skip_ws(p);
    if (*p == 'M' && (p[1] == ' ' || p[1] == ':')) {
        s.mux = DBC_MUX_SWITCH;
        p++;
    } else if (*p == 'm' && isdigit((unsigned char)p[1])) {
        s.mux = DBC_MUX_VALUE;
        p++;
        char *end;
        s.mux_value = strtol(p, &end, 10);
        p = end;
        if (*p == 'M') {
            set_err(err, errlen, line, "extended multiplexing (mNM) not supported");
            return -1;
        }
    }
    long start, len;
    double factor, offset, mn, mx;
    if ((p = expect(p, ':')) == NULL || (p = read_long(p, &start)) == NULL ||
        (p = expect(p, '|')) == NULL || (p = read_long(p, &len)) == NULL ||
        (p = expect(p, '@')) == NULL) {
        set_err(err, errlen, line, "malformed SG_ %s position", s.name);
        return -1;
    }
    if (*p != '0' && *p != '1') {
        set_err(err, errlen, line, "SG_ %s: byte order must be 0 or 1", s.name);
        return -1;
    }
    s.intel = *p == '1';
    p++;
    if (*p != '+' && *p != '-') {
        set_err(err, errlen, line, "SG_ %s: sign must be + or -", s.name);
        return -1;
    }
    s.is_signed = *p == '-';
    p++;
    if ((p = expect(p, '(')) == NULL || (p = read_double(p, &factor)) == NULL ||
        (p = expect(p, ',')) == NULL || (p = read_double(p, &offset)) == NULL ||
        (p = expect(p, ')')) == NULL || (p = expect(p, '[')) == NULL ||
        (p = read_double(p, &mn)) == NULL || (p = expect(p, '|')) == NULL ||
        (p = read_double(p, &mx)) == NULL || (p = expect(p, ']')) == NULL ||
        read_string(p, s.unit, sizeof(s.unit)) == NULL) {
        set_err(err, errlen, line, "malformed SG_ %s scaling/range/unit", s.name);
        return -1;
    }
    if (len < 1 || len > 64 || start < 0 || start > 511) {
        set_err(err, errlen, line, "SG_ %s: bad start %ld or length %ld", s.name, start, len);
        return -1;
    }
    s.start = (int)start;
    s.length = (int)len;
    s.factor = factor;
    s.offset = offset;
    s.min = mn;
    s.max = mx;
    if (sig_find_mut(m, s.name) != NULL) {
        set_err(err, errlen, line, "duplicate signal %s in %s", s.name, m->name);
        return -1;
    }
    dbc_signal *ns = realloc(m->sig, sizeof(dbc_signal) * (size_t)(m->n_sig + 1));
    if (ns == NULL) {
        set_err(err, errlen, line, "out of memory");
        return -1;
    }
    m->sig = ns;
    m->sig[m->n_sig++] = s;
    return 0;
}

/* CM_ BO_ <id> "text"; or CM_ SG_ <id> <name> "text"; (other CM_ kinds ignored) */
static int parse_cm(const char *p, dbc_db *db, int line, char *err, size_t errlen)
{
    char kind[8];
    const char *q = read_ident(p, kind, sizeof(kind));
    if (q == NULL) {
        return 0; /* CM_ "network comment"; */
    }
    if (strcmp(kind, "BO_") != 0 && strcmp(kind, "SG_") != 0) {
        return 0;
    }
    double idv;
    if ((q = read_double(q, &idv)) == NULL) {
        set_err(err, errlen, line, "malformed CM_");
        return -1;
    }
    dbc_message *m = find_mut(db, (uint32_t)idv);
    if (m == NULL) {
        set_err(err, errlen, line, "CM_ for unknown message %.0f", idv);
        return -1;
    }
    if (strcmp(kind, "BO_") == 0) {
        if (read_string(q, NULL, 0) == NULL) {
            set_err(err, errlen, line, "CM_ BO_ without text");
            return -1;
        }
        m->has_comment = 1;
        return 0;
    }
    char name[DBC_NAME_MAX];
    if ((q = read_ident(q, name, sizeof(name))) == NULL || read_string(q, NULL, 0) == NULL) {
        set_err(err, errlen, line, "malformed CM_ SG_");
        return -1;
    }
    dbc_signal *s = sig_find_mut(m, name);
    if (s == NULL) {
        set_err(err, errlen, line, "CM_ for unknown signal %s", name);
        return -1;
    }
    s->has_comment = 1;
    return 0;
}

/* VAL_ <id> <name> <value> "text" ... ; */
static int parse_val(const char *p, dbc_db *db, int line, char *err, size_t errlen)
{
    double idv;
    char name[DBC_NAME_MAX];
    if ((p = read_double(p, &idv)) == NULL || (p = read_ident(p, name, sizeof(name))) == NULL) {
        set_err(err, errlen, line, "malformed VAL_");
        return -1;
    }
    dbc_message *m = find_mut(db, (uint32_t)idv);
    dbc_signal *s = m != NULL ? sig_find_mut(m, name) : NULL;
    if (s == NULL) {
        set_err(err, errlen, line, "VAL_ for unknown signal %s", name);
        return -1;
    }
    for (;;) {
        p = skip_ws(p);
        if (*p == ';') {
            return 0;
        }
        double v;
        if ((p = read_double(p, &v)) == NULL || (p = read_string(p, NULL, 0)) == NULL) {
            set_err(err, errlen, line, "malformed VAL_ entry of %s", name);
            return -1;
        }
        s->n_values++;
    }
}

int dbc_parse(const char *text, dbc_db *db, char *err, size_t errlen)
{
    memset(db, 0, sizeof(*db));
    const char *p = text;
    int line = 1;
    while (*p != '\0') {
        const char *eol = strchr(p, '\n');
        size_t n = eol != NULL ? (size_t)(eol - p) : strlen(p);
        /* a statement ends at the end of its line, except CM_/VAL_, which end at ';' (a
           comment string may span lines) */
        char *buf = malloc(n + 1);
        if (buf == NULL) {
            set_err(err, errlen, line, "out of memory");
            dbc_free(db);
            return -1;
        }
        memcpy(buf, p, n);
        buf[n] = '\0';
        const char *s = skip_ws(buf);
        int rc = 0;
        size_t consumed = n + (eol != NULL ? 1 : 0);
        if (strncmp(s, "BO_ ", 4) == 0) {
            rc = parse_bo(s + 4, db, line, err, errlen);
        } else if (strncmp(s, "SG_ ", 4) == 0) {
            rc = parse_sg(s + 4, db, line, err, errlen);
        } else if (strncmp(s, "CM_ ", 4) == 0 || strncmp(s, "VAL_ ", 5) == 0) {
            /* gather to the terminating ';' outside quotes */
            const char *q = p;
            int inq = 0;
            while (*q != '\0' && !(*q == ';' && !inq)) {
                if (*q == '"') {
                    inq = !inq;
                }
                q++;
            }
            if (*q != ';') {
                set_err(err, errlen, line, "statement without ';'");
                free(buf);
                dbc_free(db);
                return -1;
            }
            size_t len = (size_t)(q - p) + 1;
            char *stmt = malloc(len + 1);
            if (stmt == NULL) {
                free(buf);
                dbc_free(db);
                return -1;
            }
            memcpy(stmt, p, len);
            stmt[len] = '\0';
            const char *t = skip_ws(stmt);
            rc = (t[0] == 'C') ? parse_cm(t + 4, db, line, err, errlen)
                               : parse_val(t + 5, db, line, err, errlen);
            free(stmt);
            /* continue after the ';' and the rest of its line */
            const char *after = q + 1;
            const char *e2 = strchr(after, '\n');
            consumed = (size_t)((e2 != NULL ? e2 + 1 : after + strlen(after)) - p);
        }
        free(buf);
        if (rc != 0) {
            dbc_free(db);
            return -1;
        }
        for (size_t i = 0; i < consumed; i++) {
            line += p[i] == '\n';
        }
        p += consumed;
    }
    return 0;
}

int dbc_load(const char *path, dbc_db *db, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        snprintf(err, errlen, "cannot open %s", path);
        return -1;
    }
    if (fseek(f, 0, SEEK_END) != 0) {
        fclose(f);
        snprintf(err, errlen, "cannot seek %s", path);
        return -1;
    }
    long size = ftell(f);
    rewind(f);
    if (size < 0) {
        fclose(f);
        snprintf(err, errlen, "cannot size %s", path);
        return -1;
    }
    char *text = malloc((size_t)size + 1);
    if (text == NULL) {
        fclose(f);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    size_t got = fread(text, 1, (size_t)size, f);
    fclose(f);
    text[got] = '\0';
    int rc = dbc_parse(text, db, err, errlen);
    free(text);
    return rc;
}

void dbc_free(dbc_db *db)
{
    for (int i = 0; i < db->n_msg; i++) {
        free(db->msg[i].sig);
    }
    free(db->msg);
    db->msg = NULL;
    db->n_msg = 0;
}

const dbc_message *dbc_find(const dbc_db *db, uint32_t id)
{
    for (int i = 0; i < db->n_msg; i++) {
        if (db->msg[i].id == id && !db->msg[i].extended) {
            return &db->msg[i];
        }
    }
    return NULL;
}

const dbc_signal *dbc_signal_find(const dbc_message *m, const char *name)
{
    for (int i = 0; i < m->n_sig; i++) {
        if (strcmp(m->sig[i].name, name) == 0) {
            return &m->sig[i];
        }
    }
    return NULL;
}

static int bit_at(const uint8_t *data, int len, int pos, int *bit)
{
    if (pos < 0 || pos / 8 >= len) {
        return -1;
    }
    *bit = (data[pos / 8] >> (pos % 8)) & 1;
    return 0;
}

int dbc_raw(const dbc_signal *s, const uint8_t *data, int len, int64_t *raw)
{
    uint64_t v = 0;
    if (s->intel) {
        /* bit i of the value is at absolute position start + i (byte*8 + bit, LSB = 0) */
        for (int i = 0; i < s->length; i++) {
            int b;
            if (bit_at(data, len, s->start + i, &b) != 0) {
                return -1;
            }
            v |= (uint64_t)b << i;
        }
    } else {
        /* start = MSB; walk down within a byte, then to bit 7 of the next byte */
        int pos = s->start;
        for (int i = 0; i < s->length; i++) {
            int b;
            if (bit_at(data, len, pos, &b) != 0) {
                return -1;
            }
            v = (v << 1) | (uint64_t)b;
            pos = (pos % 8 == 0) ? pos + 15 : pos - 1;
        }
    }
    if (s->is_signed && s->length < 64 && ((v >> (s->length - 1)) & 1u) != 0u) {
        v |= ~(uint64_t)0 << s->length;
    }
    memcpy(raw, &v, sizeof(v));
    return 0;
}

int dbc_phys(const dbc_signal *s, const uint8_t *data, int len, double *value)
{
    int64_t raw;
    if (dbc_raw(s, data, len, &raw) != 0) {
        return -1;
    }
    *value = (s->is_signed ? (double)raw : (double)(uint64_t)raw) * s->factor + s->offset;
    return 0;
}

int dbc_signal_active(const dbc_message *m, const dbc_signal *s, const uint8_t *data, int len)
{
    if (s->mux != DBC_MUX_VALUE) {
        return 1;
    }
    for (int i = 0; i < m->n_sig; i++) {
        if (m->sig[i].mux == DBC_MUX_SWITCH) {
            int64_t sw;
            if (dbc_raw(&m->sig[i], data, len, &sw) != 0) {
                return 0;
            }
            return sw == s->mux_value;
        }
    }
    return 0; /* mN without a switch */
}
