/* pg_svg: see pg_svg.h. */
#include "util/pg_svg.h"
#include "util/pg_file.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void put(pg_svg *s, const char *text, size_t n)
{
    if (s->oom || s->finished) /* nothing after </svg> */
        return;
    if (s->len + n + 1 > s->cap) {
        size_t cap = s->cap ? s->cap : 4096;
        while (s->len + n + 1 > cap)
            cap *= 2;
        char *nb = realloc(s->buf, cap);
        if (!nb) {
            s->oom = 1;
            return;
        }
        s->buf = nb;
        s->cap = cap;
    }
    memcpy(s->buf + s->len, text, n);
    s->len += n;
    s->buf[s->len] = '\0';
}

static void putf(pg_svg *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void putf(pg_svg *s, const char *fmt, ...)
{
    char tmp[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (n < 0)
        return;
    if ((size_t)n < sizeof tmp) {
        put(s, tmp, (size_t)n);
        return;
    }
    char *big = malloc((size_t)n + 1);
    if (!big) {
        s->oom = 1;
        return;
    }
    va_start(ap, fmt);
    vsnprintf(big, (size_t)n + 1, fmt, ap);
    va_end(ap);
    put(s, big, (size_t)n);
    free(big);
}

/* Text content and attribute values: the five XML specials escaped,
 * control characters (not allowed in XML 1.0) dropped. */
static void put_escaped(pg_svg *s, const char *t)
{
    for (; t && *t; t++) {
        unsigned char c = (unsigned char)*t;
        switch (c) {
        case '<': put(s, "&lt;", 4); break;
        case '>': put(s, "&gt;", 4); break;
        case '&': put(s, "&amp;", 5); break;
        case '"': put(s, "&quot;", 6); break;
        case '\'': put(s, "&apos;", 6); break;
        default:
            if (c >= 0x20 || c == '\t' || c == '\n')
                put(s, (const char *)&c, 1);
        }
    }
}

void pg_svg_init(pg_svg *s, double width, double height)
{
    memset(s, 0, sizeof *s);
    s->width = width;
    s->height = height;
    putf(s,
         "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
         "viewBox=\"0 0 %.0f %.0f\" font-family=\"sans-serif\">\n",
         width, height, width, height);
    putf(s, "<rect x=\"0\" y=\"0\" width=\"%.0f\" height=\"%.0f\" fill=\"#ffffff\"/>\n", width,
         height);
}

void pg_svg_free(pg_svg *s)
{
    free(s->buf);
    memset(s, 0, sizeof *s);
}

void pg_svg_line(pg_svg *s, double x1, double y1, double x2, double y2, const char *stroke,
                 double width, const char *dash)
{
    if (!isfinite(x1) || !isfinite(y1) || !isfinite(x2) || !isfinite(y2))
        return;
    putf(s, "<line x1=\"%.2f\" y1=\"%.2f\" x2=\"%.2f\" y2=\"%.2f\" stroke=\"", x1, y1, x2, y2);
    put_escaped(s, stroke);
    putf(s, "\" stroke-width=\"%.2f\"", width);
    if (dash) {
        put(s, " stroke-dasharray=\"", 19);
        put_escaped(s, dash);
        put(s, "\"", 1);
    }
    put(s, "/>\n", 3);
}

void pg_svg_rect(pg_svg *s, double x, double y, double w, double h, const char *fill,
                 const char *stroke, double opacity)
{
    putf(s, "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"", x, y, w, h);
    put_escaped(s, fill ? fill : "none");
    put(s, "\" stroke=\"", 10);
    put_escaped(s, stroke ? stroke : "none");
    putf(s, "\" opacity=\"%.3g\"/>\n", opacity);
}

void pg_svg_text(pg_svg *s, double x, double y, const char *text, double size, const char *anchor,
                 const char *fill, double rotate)
{
    putf(s, "<text x=\"%.2f\" y=\"%.2f\" font-size=\"%.1f\" text-anchor=\"", x, y, size);
    put_escaped(s, anchor ? anchor : "start");
    put(s, "\" fill=\"", 8);
    put_escaped(s, fill ? fill : "#000000");
    put(s, "\"", 1);
    if (rotate != 0.0)
        putf(s, " transform=\"rotate(%.1f %.2f %.2f)\"", rotate, x, y);
    put(s, ">", 1);
    put_escaped(s, text);
    put(s, "</text>\n", 8);
}

void pg_svg_polyline(pg_svg *s, const double *x, const double *y, size_t n, const char *stroke,
                     double width)
{
    size_t i = 0;
    while (i < n) {
        while (i < n && !(isfinite(x[i]) && isfinite(y[i])))
            i++;
        size_t j = i;
        while (j < n && isfinite(x[j]) && isfinite(y[j]))
            j++;
        if (j > i) {
            put(s, "<polyline fill=\"none\" stroke=\"", 30);
            put_escaped(s, stroke);
            putf(s, "\" stroke-width=\"%.2f\" stroke-linejoin=\"round\" points=\"", width);
            for (size_t k = i; k < j; k++)
                putf(s, "%s%.2f,%.2f", k > i ? " " : "", x[k], y[k]);
            /* a single point still shows as a dot */
            if (j - i == 1)
                putf(s, " %.2f,%.2f", x[i] + 0.01, y[i]);
            put(s, "\"/>\n", 4);
        }
        i = j;
    }
}

double pg_svg_panel_x(const pg_svg_panel *p, double x)
{
    double r = p->x1 - p->x0;
    return p->px + (r != 0.0 ? (x - p->x0) / r : 0.5) * p->pw;
}

double pg_svg_panel_y(const pg_svg_panel *p, double y)
{
    double a = p->y0, b = p->y1;
    if (p->log_y) {
        if (!(y > 0.0) || !(a > 0.0) || !(b > 0.0))
            return NAN;
        y = log10(y), a = log10(a), b = log10(b);
    }
    double r = b - a;
    return p->py + p->ph - (r != 0.0 ? (y - a) / r : 0.5) * p->ph;
}

double pg_svg_nice_step(double range, int n)
{
    if (!(range > 0.0) || !isfinite(range) || n < 1)
        return 1.0;
    double raw = range / n, mag = pow(10.0, floor(log10(raw))), f = raw / mag;
    double nice = f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0;
    return nice * mag;
}

static void tick_label(char *out, size_t cap, double v, double step)
{
    if (fabs(v) < step * 1e-9)
        v = 0.0;
    int decimals = step >= 1.0 ? 0 : (int)ceil(-log10(step) - 1e-9);
    if (decimals > 8 || fabs(v) >= 1e6)
        snprintf(out, cap, "%.3g", v);
    else
        snprintf(out, cap, "%.*f", decimals, v);
}

void pg_svg_axes(pg_svg *s, const pg_svg_panel *p, int xticks, int yticks, const char *xlabel,
                 const char *ylabel)
{
    char lab[64];
    pg_svg_rect(s, p->px, p->py, p->pw, p->ph, "none", "#444444", 1.0);
    double xs = pg_svg_nice_step(p->x1 - p->x0, xticks);
    if (xticks > 0 && p->x1 > p->x0)
        for (double v = ceil(p->x0 / xs - 1e-9) * xs; v <= p->x1 + xs * 1e-9; v += xs) {
            double x = pg_svg_panel_x(p, v);
            pg_svg_line(s, x, p->py, x, p->py + p->ph, "#dddddd", 0.5, NULL);
            tick_label(lab, sizeof lab, v, xs);
            pg_svg_text(s, x, p->py + p->ph + 12, lab, 9, "middle", "#444444", 0);
        }
    if (yticks > 0 && p->log_y && p->y0 > 0 && p->y1 > p->y0) {
        /* decades; over a short range also 2 and 5 (or every digit) times them */
        static const double sets[3][9] = {{1}, {1, 2, 5}, {1, 2, 3, 4, 5, 6, 7, 8, 9}};
        static const int sizes[3] = {1, 3, 9};
        double e0 = floor(log10(p->y0)), e1 = ceil(log10(p->y1));
        int set = 0;
        for (set = 0; set < 3; set++) {
            int count = 0;
            for (double e = e0; e <= e1; e += 1.0)
                for (int k = 0; k < sizes[set]; k++) {
                    double v = sets[set][k] * pow(10.0, e);
                    count += v >= p->y0 * (1 - 1e-9) && v <= p->y1 * (1 + 1e-9);
                }
            if (count >= 3 || set == 2)
                break;
        }
        for (double e = e0; e <= e1; e += 1.0)
            for (int k = 0; k < sizes[set]; k++) {
                double v = sets[set][k] * pow(10.0, e);
                if (v < p->y0 * (1 - 1e-9) || v > p->y1 * (1 + 1e-9))
                    continue;
                double y = pg_svg_panel_y(p, v);
                pg_svg_line(s, p->px, y, p->px + p->pw, y, "#dddddd", 0.5, NULL);
                snprintf(lab, sizeof lab, "%g", v);
                pg_svg_text(s, p->px - 4, y + 3, lab, 9, "end", "#444444", 0);
            }
    } else if (yticks > 0 && p->y1 > p->y0) {
        double ys = pg_svg_nice_step(p->y1 - p->y0, yticks);
        for (double v = ceil(p->y0 / ys - 1e-9) * ys; v <= p->y1 + ys * 1e-9; v += ys) {
            double y = pg_svg_panel_y(p, v);
            pg_svg_line(s, p->px, y, p->px + p->pw, y, "#dddddd", 0.5, NULL);
            tick_label(lab, sizeof lab, v, ys);
            pg_svg_text(s, p->px - 4, y + 3, lab, 9, "end", "#444444", 0);
        }
    }
    if (xlabel)
        pg_svg_text(s, p->px + p->pw / 2, p->py + p->ph + 26, xlabel, 10, "middle", "#000000", 0);
    if (ylabel)
        pg_svg_text(s, p->px - 34, p->py + p->ph / 2, ylabel, 10, "middle", "#000000", -90);
}

void pg_svg_plot(pg_svg *s, const pg_svg_panel *p, const double *x, const double *y, size_t n,
                 const char *stroke, double width)
{
    double *px = malloc((n ? n : 1) * sizeof *px), *py = malloc((n ? n : 1) * sizeof *py);
    if (!px || !py) {
        free(px);
        free(py);
        s->oom = 1;
        return;
    }
    double top = p->py, bottom = p->py + p->ph, left = p->px, right = p->px + p->pw;
    for (size_t i = 0; i < n; i++) {
        px[i] = isfinite(x[i]) ? pg_svg_panel_x(p, x[i]) : NAN;
        py[i] = isfinite(y[i]) ? pg_svg_panel_y(p, y[i]) : NAN;
        if (isfinite(px[i]))
            px[i] = px[i] < left ? left : px[i] > right ? right : px[i];
        if (isfinite(py[i]))
            py[i] = py[i] < top ? top : py[i] > bottom ? bottom : py[i];
    }
    pg_svg_polyline(s, px, py, n, stroke, width);
    free(px);
    free(py);
}

int pg_svg_finish(pg_svg *s, pg_err *err)
{
    if (!s->finished) {
        put(s, "</svg>\n", 7);
        s->finished = 1;
    }
    if (s->oom || !s->buf)
        return pg_err_fail(err, "svg: out of memory while building the picture");
    return 0;
}

int pg_svg_write(pg_svg *s, const char *path, pg_err *err)
{
    if (pg_svg_finish(s, err) != 0)
        return -1;
    return pg_file_write_atomic(path, s->buf, s->len, err);
}
