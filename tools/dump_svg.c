/* SPDX-License-Identifier: MIT */
/**
 * @file dump_svg.c
 * @brief SVG plot of angles over time.
 */
#include "dump_svg.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define SVG_W      960.0
#define SVG_PANEL  230.0
#define SVG_TOP    50.0
#define SVG_LEFT   80.0
#define SVG_RIGHT  200.0
#define SVG_BOTTOM 40.0
#define SVG_GAP    30.0

static const char *const svg_colors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd",
                                         "#8c564b", "#e377c2", "#17becf", "#7f7f7f"};

/* Escapes &, <, > and quotes for SVG text. */
static void svg_text(FILE *fp, const char *s)
{
    for (; *s != '\0'; s++) {
        switch (*s) {
        case '&':
            fputs("&amp;", fp);
            break;
        case '<':
            fputs("&lt;", fp);
            break;
        case '>':
            fputs("&gt;", fp);
            break;
        case '"':
            fputs("&quot;", fp);
            break;
        default:
            fputc((unsigned char)*s >= 0x20 ? *s : '?', fp);
        }
    }
}

/* A "nice" tick step (1, 2, 5 times a power of ten) for about 5 ticks over span. */
static double svg_step(double span)
{
    if (!(span > 0.0)) {
        return 1.0;
    }
    double raw = span / 5.0;
    double p = pow(10.0, floor(log10(raw)));
    double m = raw / p;
    return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

int svg_plot_write(FILE *fp, const char *title, const char *const names[3],
                   const svg_series *series, size_t nseries)
{
    if (fp == NULL || title == NULL || names == NULL || (series == NULL && nseries > 0)) {
        return -1;
    }
    double t0 = INFINITY, t1 = -INFINITY;
    double lo[3] = {INFINITY, INFINITY, INFINITY};
    double hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    size_t nvalid = 0;
    for (size_t s = 0; s < nseries; s++) {
        for (size_t i = 0; i < series[s].n; i++) {
            const svg_point *p = &series[s].pts[i];
            if (p->invalid || !isfinite(p->t)) {
                continue;
            }
            t0 = fmin(t0, p->t);
            t1 = fmax(t1, p->t);
            for (int a = 0; a < 3; a++) {
                if (isfinite(p->deg[a])) {
                    lo[a] = fmin(lo[a], p->deg[a]);
                    hi[a] = fmax(hi[a], p->deg[a]);
                }
            }
            nvalid++;
        }
    }
    if (nvalid == 0) {
        t0 = 0.0;
        t1 = 1.0;
    }
    if (!(t1 > t0)) {
        t1 = t0 + 1.0;
    }
    /* time labels: log timestamps (candump -l: seconds since 1970, about 1.7e9) would all
     * print alike at %g's six digits, so from 1e5 s on they count from a whole-second
     * origin, which the axis title names */
    const double origin = fabs(t0) >= 1e5 ? floor(t0) : 0.0;
    /* time tick k at k ts, for k from ceil(t0 / ts) to floor(t1 / ts), each end taken with a
     * slack of a few roundings of those quotients: log timestamps (about 1.7e9 s) leave
     * t / ts only ~1e-5 ticks of precision, so a fixed slack could not decide the ends */
    const double ts = svg_step(t1 - t0);
    const double tslack = 1e-6 + 8.0 * DBL_EPSILON * fmax(fabs(t0), fabs(t1)) / ts;
    const long long kfirst = (long long)ceil(t0 / ts - tslack);
    const long long klast = (long long)floor(t1 / ts + tslack);
    const double pw = SVG_W - SVG_LEFT - SVG_RIGHT;
    const double ph = SVG_PANEL - SVG_GAP;
    const double height = SVG_TOP + 3.0 * SVG_PANEL + SVG_BOTTOM;
    fprintf(fp,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.0f\" "
            "height=\"%.0f\" viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\" "
            "font-size=\"12\">\n"
            "<rect x=\"0\" y=\"0\" width=\"%.0f\" height=\"%.0f\" fill=\"white\"/>\n"
            "<text x=\"%.0f\" y=\"24\" font-size=\"16\" font-weight=\"bold\">",
            SVG_W, height, SVG_W, height, SVG_W, height, SVG_LEFT);
    svg_text(fp, title);
    fputs("</text>\n", fp);
    for (int a = 0; a < 3; a++) {
        double y0 = SVG_TOP + a * SVG_PANEL;
        double vlo = lo[a], vhi = hi[a];
        if (!(vhi >= vlo)) {
            vlo = -1.0;
            vhi = 1.0;
        }
        if (vhi - vlo < 1.0) {
            double mid = 0.5 * (vhi + vlo);
            vlo = mid - 0.5;
            vhi = mid + 0.5;
        }
        double step = svg_step(vhi - vlo);
        vlo = floor(vlo / step) * step;
        vhi = ceil(vhi / step) * step;
        fprintf(fp,
                "<g>\n<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" "
                "stroke=\"black\"/>\n",
                SVG_LEFT, y0, pw, ph);
        fprintf(fp,
                "<text x=\"20\" y=\"%.1f\" transform=\"rotate(-90 20 %.1f)\" "
                "text-anchor=\"middle\">",
                y0 + ph / 2, y0 + ph / 2);
        svg_text(fp, names[a]);
        fputs(" (deg)</text>\n", fp);
        /* ticks from an integer count: no rounding drift from repeated sums */
        for (int i = 0; vlo + (double)i * step <= vhi + 1e-9 * step; i++) {
            const double v = vlo + (double)i * step;
            double y = y0 + ph - (v - vlo) / (vhi - vlo) * ph;
            fprintf(fp,
                    "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#dddddd\"/>"
                    "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
                    SVG_LEFT, y, SVG_LEFT + pw, y, SVG_LEFT - 6, y + 4, fabs(v) < 1e-9 ? 0.0 : v);
        }
        for (long long k = kfirst; k <= klast; k++) {
            const double t = (double)k * ts;
            /* t - origin carries the rounding of t (2.4e-7 s near 1.7e9): below a step of 1 s,
             * whose multiples the labels are (origin is whole), rounded to that step */
            const double label = ts < 1.0 ? nearbyint((t - origin) / ts) * ts : t - origin;
            double x = SVG_LEFT + (t - t0) / (t1 - t0) * pw;
            fprintf(fp,
                    "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#eeeeee\"/>"
                    "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n",
                    x, y0, x, y0 + ph, x, y0 + ph + 14, fabs(label) < 1e-6 * ts ? 0.0 : label);
        }
        if (nvalid == 0) {
            fprintf(fp, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">no data</text>\n",
                    SVG_LEFT + pw / 2, y0 + ph / 2);
        }
        for (size_t s = 0; s < nseries; s++) {
            const char *col = svg_colors[s % (sizeof svg_colors / sizeof svg_colors[0])];
            int open = 0;
            for (size_t i = 0; i < series[s].n; i++) {
                const svg_point *p = &series[s].pts[i];
                if (p->invalid || !isfinite(p->deg[a]) || !isfinite(p->t)) {
                    if (open) {
                        fputs("\"/>\n", fp);
                        open = 0;
                    }
                    continue;
                }
                double x = SVG_LEFT + (p->t - t0) / (t1 - t0) * pw;
                double y = y0 + ph - (p->deg[a] - vlo) / (vhi - vlo) * ph;
                if (!open) {
                    fprintf(fp,
                            "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"1.5\" "
                            "points=\"",
                            col);
                    open = 1;
                }
                fprintf(fp, "%.1f,%.1f ", x, y);
            }
            if (open) {
                fputs("\"/>\n", fp);
            }
            for (size_t i = 0; i < series[s].n; i++) {
                const svg_point *p = &series[s].pts[i];
                if (p->invalid || p->lock == 0 || !isfinite(p->t)) {
                    continue;
                }
                double x = SVG_LEFT + (p->t - t0) / (t1 - t0) * pw;
                fprintf(fp,
                        "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"red\" "
                        "stroke-width=\"2\"/>\n",
                        x, y0 + ph - 8, x, y0 + ph);
            }
        }
        fputs("</g>\n", fp);
    }
    fprintf(fp, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">time (s)", SVG_LEFT + pw / 2,
            height - 8);
    if (origin != 0.0) {
        fprintf(fp, " since %.0f", origin);
    }
    fputs("</text>\n", fp);
    double ly = SVG_TOP + 10;
    for (size_t s = 0; s < nseries; s++) {
        const char *col = svg_colors[s % (sizeof svg_colors / sizeof svg_colors[0])];
        fprintf(fp,
                "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                "stroke-width=\"3\"/><text x=\"%.1f\" y=\"%.1f\">",
                SVG_W - SVG_RIGHT + 15, ly, SVG_W - SVG_RIGHT + 40, ly, col, SVG_W - SVG_RIGHT + 46,
                ly + 4);
        svg_text(fp, series[s].label);
        fputs("</text>\n", fp);
        ly += 18;
    }
    fprintf(fp,
            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"red\" "
            "stroke-width=\"2\"/><text x=\"%.1f\" y=\"%.1f\">gimbal lock</text>\n",
            SVG_W - SVG_RIGHT + 27, ly - 6, SVG_W - SVG_RIGHT + 27, ly + 2, SVG_W - SVG_RIGHT + 46,
            ly + 2);
    fputs("</svg>\n", fp);
    return ferror(fp) ? -1 : 0;
}
