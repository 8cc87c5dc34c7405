/* pg_svg: a small SVG writer for the project's pictures (phase channels of a
 * clip, training-loss curves), with no dependency.
 *
 * A picture is built into a growable text buffer: shapes in pixel
 * coordinates (lines, rectangles, polylines, text), and "panels" that map a
 * data range onto a rectangle and draw axes with rounded ("nice") tick
 * values. Text is XML-escaped. A non-finite data value breaks a polyline
 * into pieces instead of drawing a spike. pg_svg_finish closes the document;
 * pg_svg_write stores it atomically. */
#ifndef PG_SVG_H
#define PG_SVG_H

#include <stddef.h>
#include "util/pg_err.h"

typedef struct pg_svg {
    char *buf;     /* NUL-terminated document so far */
    size_t len;
    size_t cap;
    int oom;       /* an allocation failed; finish/write report it */
    int finished;  /* </svg> written */
    double width;  /* pixels */
    double height;
} pg_svg;

/* Starts a document of width x height pixels on a white background. */
void pg_svg_init(pg_svg *s, double width, double height);
void pg_svg_free(pg_svg *s);

/* stroke: a colour such as "#1f77b4" or "none"; dash may be NULL (solid). */
void pg_svg_line(pg_svg *s, double x1, double y1, double x2, double y2, const char *stroke,
                 double width, const char *dash);
void pg_svg_rect(pg_svg *s, double x, double y, double w, double h, const char *fill,
                 const char *stroke, double opacity);
/* anchor: "start", "middle" or "end". rotate: degrees about (x, y). */
void pg_svg_text(pg_svg *s, double x, double y, const char *text, double size, const char *anchor,
                 const char *fill, double rotate);
/* Pixel coordinates; points with a non-finite coordinate are skipped and
 * split the line. */
void pg_svg_polyline(pg_svg *s, const double *x, const double *y, size_t n, const char *stroke,
                     double width);

/* A plot area: the data window [x0, x1] x [y0, y1] drawn into the pixel
 * rectangle (px, py, pw, ph); y grows upwards. log_y: y is drawn on a
 * log10 scale (y0, y1 > 0; values <= 0 are treated as missing). */
typedef struct pg_svg_panel {
    double px, py, pw, ph;
    double x0, x1, y0, y1;
    int log_y;
} pg_svg_panel;

/* Data to pixels (NaN for values outside a log axis' domain). */
double pg_svg_panel_x(const pg_svg_panel *p, double x);
double pg_svg_panel_y(const pg_svg_panel *p, double y);

/* Frame, grid lines, tick labels (about `xticks`/`yticks` of them, at
 * 1-2-5 steps; decades on a log axis) and axis titles (may be NULL). */
void pg_svg_axes(pg_svg *s, const pg_svg_panel *p, int xticks, int yticks, const char *xlabel,
                 const char *ylabel);
/* Data polyline through the panel; values outside the window are clamped
 * to its edge so a curve never leaves its panel. */
void pg_svg_plot(pg_svg *s, const pg_svg_panel *p, const double *x, const double *y, size_t n,
                 const char *stroke, double width);

/* Rounded tick step for a range split into about n parts (1, 2 or 5 x 10^k). */
double pg_svg_nice_step(double range, int n);

/* Closes the document; -1 when memory ran out while building it. */
int pg_svg_finish(pg_svg *s, pg_err *err);
/* Finishes (if needed) and writes the document atomically to path. */
int pg_svg_write(pg_svg *s, const char *path, pg_err *err);

#endif
