/* pg_svg: a well-formed document (one root, balanced, closed), escaped
 * text, polylines split at missing values, panel mapping (linear and log),
 * nice tick steps, nothing written after the end, atomic write. */
#include "check.h"
#include "util/pg_file.h"
#include "util/pg_svg.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static size_t count(const char *s, const char *needle)
{
    size_t n = 0;
    for (const char *p = strstr(s, needle); p; p = strstr(p + 1, needle))
        n++;
    return n;
}

int main(void)
{
    pg_err e = {0};
    pg_svg g;
    pg_svg_init(&g, 300, 200);
    pg_svg_text(&g, 10, 20, "a<b & \"c\" 'd'\x01", 12, "start", NULL, 0);
    double x[6] = {0, 1, NAN, 3, 4, 5}, y[6] = {0, 1, 2, 3, INFINITY, 5};
    pg_svg_polyline(&g, x, y, 6, "#123456", 1);
    pg_svg_panel p = {50, 20, 200, 100, 0, 10, -1, 1, 0};
    pg_svg_axes(&g, &p, 5, 4, "time (s)", "value");
    double px[3] = {0, 5, 10}, py[3] = {-5, 0, 0.5};
    pg_svg_plot(&g, &p, px, py, 3, "#ff0000", 1.5);
    CHECK(pg_svg_finish(&g, &e) == 0);
    const char *d = g.buf;
    CHECK(strncmp(d, "<svg ", 5) == 0 && strstr(d, "xmlns=\"http://www.w3.org/2000/svg\""));
    CHECK(g.len >= 7 && strcmp(d + g.len - 7, "</svg>\n") == 0);
    CHECK(count(d, "<svg") == 1 && count(d, "</svg>") == 1);
    CHECK(count(d, "<text") == count(d, "</text>"));
    CHECK(strstr(d, ">a&lt;b &amp; &quot;c&quot; &apos;d&apos;</text>") != NULL);
    /* the polyline (0,0) (1,1) | (3,3) | (5,5): three pieces, plus the plot */
    CHECK(count(d, "<polyline") == 4);
    CHECK(strstr(d, "points=\"0.00,0.00 1.00,1.00\"") != NULL);
    CHECK(strstr(d, "points=\"3.00,3.00 3.01,3.00\"") != NULL); /* a lone point stays visible */
    /* plot: y = -5 clamps to the panel's bottom (120), x 5 -> 150, y 0 -> 70 */
    CHECK(strstr(d, "points=\"50.00,120.00 150.00,70.00 250.00,45.00\"") != NULL);
    CHECK(strstr(d, ">time (s)</text>") && strstr(d, "rotate(-90.0"));
    CHECK(strstr(d, ">-1.0</text>") && strstr(d, ">0.5</text>")); /* y ticks at 0.5 steps */
    /* nothing after the end */
    size_t len = g.len;
    pg_svg_line(&g, 0, 0, 1, 1, "#000", 1, NULL);
    CHECK(g.len == len);
    char path[512];
    snprintf(path, sizeof path, "%s/a.svg", check_tmpdir());
    CHECK(pg_svg_write(&g, path, &e) == 0);
    pg_file f;
    CHECK(pg_file_read(&f, path, 1 << 20, &e) == 0 && f.size == len && memcmp(f.data, d, len) == 0);
    pg_file_free(&f);
    pg_svg_free(&g);

    /* mapping and ticks */
    pg_svg_panel q = {0, 0, 100, 100, 0, 1, 1e-3, 1e-1, 1};
    CHECK_NEAR(pg_svg_panel_y(&q, 1e-2), 50, 1e-9);
    CHECK(isnan(pg_svg_panel_y(&q, 0)) && isnan(pg_svg_panel_y(&q, -1)));
    CHECK_NEAR(pg_svg_panel_x(&q, 0.25), 25, 1e-9);
    CHECK_NEAR(pg_svg_nice_step(10, 5), 2, 0);
    CHECK_NEAR(pg_svg_nice_step(0.9, 4), 0.2, 1e-12);
    CHECK_NEAR(pg_svg_nice_step(7, 1), 5, 0);
    CHECK_NEAR(pg_svg_nice_step(0, 4), 1, 0);
    /* a log axis over less than a decade still gets labelled ticks */
    pg_svg_init(&g, 100, 100);
    pg_svg_panel r = {10, 10, 80, 80, 0, 1, 0.015, 0.07, 1};
    pg_svg_axes(&g, &r, 2, 4, NULL, NULL);
    CHECK(pg_svg_finish(&g, &e) == 0);
    CHECK(strstr(g.buf, ">0.02</text>") && strstr(g.buf, ">0.05</text>"));
    pg_svg_free(&g);
    return check_report("test_svg");
}
