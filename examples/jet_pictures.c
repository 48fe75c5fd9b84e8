/* granjet-jet's pictures (jet_pictures.h): everything they show is read
 * from the experiment: its handles, results and parameters. */
#define _POSIX_C_SOURCE 200809L
#include "jet_pictures.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef GJ_HAVE_CAIRO
#include <cairo.h>
#ifdef GJ_HAVE_FONTCONFIG
#include <fontconfig/fontconfig.h>
#endif
#endif

#define PROG "granjet-jet"

char *jet_path(const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *p = malloc(n);
    if (p) snprintf(p, n, "%s/%s", dir, name);
    return p;
}

#ifdef GJ_HAVE_CAIRO
#define PI 3.14159265358979323846

/* What the pictures draw, in radii (impact.h's results). */
typedef struct {
    double hx, hy, top;        /* the target's half-extents and upstream face */
    double dj, lateral;        /* jet width, the cone's mode */
    double cut_y, cut_dx;      /* the cone's cut */
    double fx0, fx1, fy0, fy1; /* the field's grid */
    double fnx, fny;
    double shape, u0;          /* GJ_TARGET_*, the jet's speed (parameters) */
} scene;

/* The grains at the end of the run. */
typedef struct {
    double *x, *y, *vx, *vy, *r;
    uint32_t *flags;
    size_t n;
} frame;

static void colour(double u, double *r, double *g, double *b)
{
    static const double c[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                   {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                   {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
    double s = 8 * (u > 1 ? 1 : u >= 0 ? u : 0), *out[3] = {r, g, b};
    int k = s < 7 ? (int)s : 7;
    double w = s - k;
    for (int q = 0; q < 3; q++) *out[q] = ((1 - w) * c[k][q] + w * c[k + 1][q]) / 255;
}

/* World-to-pixel map of a plot area. */
typedef struct {
    double x0, y0, x1, y1; /* world box */
    double px, py, pw, ph; /* pixel box */
} view;

static double vx_(const view *v, double x) { return v->px + (x - v->x0) / (v->x1 - v->x0) * v->pw; }
static double vy_(const view *v, double y) { return v->py + (v->y1 - y) / (v->y1 - v->y0) * v->ph; }

/* A view of the world box fitting max_w x max_h pixels at equal scales. */
static view make_view(double x0, double y0, double x1, double y1, double max_w, double max_h)
{
    double sc = fmin(max_w / (x1 - x0), max_h / (y1 - y0));
    view v = {x0, y0, x1, y1, 70, 60, (x1 - x0) * sc, (y1 - y0) * sc};
    return v;
}

/* A white page for the view, with room for the axes and the legend. */
static cairo_t *page(const view *v, cairo_surface_t **surf)
{
    *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, (int)(v->pw + 200), (int)(v->ph + 110));
    cairo_t *cr = cairo_create(*surf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    return cr;
}

static void draw_text(cairo_t *cr, double x, double y, double size, const char *s)
{
    cairo_set_font_size(cr, size);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, s);
}

static double nice_step(double span)
{
    double raw = span / 6, p10 = pow(10, floor(log10(raw)));
    double m = raw / p10;
    return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p10;
}

/* Frame, ticks in radii and axis names around the view. */
static void draw_axes(cairo_t *cr, const view *v)
{
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, v->px, v->py, v->pw, v->ph);
    cairo_stroke(cr);
    char buf[32];
    double st = nice_step(fmax(v->x1 - v->x0, v->y1 - v->y0));
    for (double x = ceil(v->x0 / st) * st; x <= v->x1; x += st) {
        double X = vx_(v, x);
        cairo_move_to(cr, X, v->py + v->ph);
        cairo_line_to(cr, X, v->py + v->ph + 5);
        cairo_stroke(cr);
        snprintf(buf, sizeof buf, "%g", x);
        draw_text(cr, X - 10, v->py + v->ph + 18, 11, buf);
    }
    for (double y = ceil(v->y0 / st) * st; y <= v->y1; y += st) {
        double Y = vy_(v, y);
        cairo_move_to(cr, v->px - 5, Y);
        cairo_line_to(cr, v->px, Y);
        cairo_stroke(cr);
        snprintf(buf, sizeof buf, "%g", y);
        draw_text(cr, v->px - 45, Y + 4, 11, buf);
    }
    draw_text(cr, v->px + v->pw / 2 - 60, v->py + v->ph + 36, 12, "x (mean grain radii)");
    cairo_save(cr);
    cairo_move_to(cr, 16, v->py + v->ph / 2 + 40);
    cairo_rotate(cr, -PI / 2);
    cairo_set_font_size(cr, 12);
    cairo_show_text(cr, "y (mean grain radii)");
    cairo_restore(cr);
}

static void draw_colourbar(cairo_t *cr, double x, double y, double h, double vmax,
                           const char *label)
{
    for (int k = 0; k < 200; k++) {
        double r, g, b;
        colour(k / 199.0, &r, &g, &b);
        cairo_set_source_rgb(cr, r, g, b);
        cairo_rectangle(cr, x, y + h - (k + 1) * h / 200, 18, h / 200 + 0.5);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, x, y, 18, h);
    cairo_stroke(cr);
    char buf[32];
    for (int k = 0; k <= 4; k++) {
        snprintf(buf, sizeof buf, k == 4 && vmax == 1.0 ? ">= %.2g" : "%.2g", vmax * k / 4);
        draw_text(cr, x + 24, y + h - k * h / 4 + 4, 11, buf);
    }
    draw_text(cr, x - 10, y - 10, 12, label);
}

/* A square of colour (r, g, g) at (x, y) and its label in black. */
static void swatch(cairo_t *cr, double x, double y, double r, double g, const char *label)
{
    cairo_set_source_rgb(cr, r, g, g);
    cairo_rectangle(cr, x, y, 12, 12);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, x + 18, y + 11, 11, label);
}

static void draw_target(cairo_t *cr, const view *v, const scene *s)
{
    if (s->shape == GJ_TARGET_DISC) {
        cairo_new_path(cr);
        cairo_arc(cr, vx_(v, 0), vy_(v, 0), s->hx * v->pw / (v->x1 - v->x0), 0, 2 * PI);
    } else {
        cairo_rectangle(cr, vx_(v, -s->hx), vy_(v, s->hy), vx_(v, s->hx) - vx_(v, -s->hx),
                        vy_(v, -s->hy) - vy_(v, s->hy));
    }
}

static cairo_status_t png_write(void *closure, const unsigned char *data, unsigned int length)
{
    return gj_file_write(closure, data, length) == GJ_OK ? CAIRO_STATUS_SUCCESS
                                                         : CAIRO_STATUS_WRITE_ERROR;
}

/* Through the library's atomic writer, so that a PNG too is complete or
 * absent. */
static int png_finish(cairo_surface_t *surf, cairo_t *cr, const char *path)
{
    cairo_destroy(cr);
    gj_file *f = NULL;
    gj_status st = gj_file_create(&f);
    if (st == GJ_OK) st = gj_file_open(f, path);
    cairo_status_t cs = st == GJ_OK ? cairo_surface_write_to_png_stream(surf, png_write, f)
                                    : CAIRO_STATUS_SUCCESS;
    cairo_surface_destroy(surf);
    if (st == GJ_OK && cs == CAIRO_STATUS_SUCCESS) st = gj_file_commit(f); /* else dropped */
    if (st != GJ_OK || cs != CAIRO_STATUS_SUCCESS)
        fprintf(stderr, PROG ": cannot write %s: %s\n", path,
                st != GJ_OK ? gj_file_errmsg(f) : cairo_status_to_string(cs));
    gj_file_destroy(f);
    return st == GJ_OK && cs == CAIRO_STATUS_SUCCESS ? 0 : -1;
}

static int picture_snapshot(const char *path, const frame *f, const scene *s, const char *title,
                            double t)
{
    /* Show where the grains are (the domain is larger than the flow). */
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (size_t i = 0; i < f->n; i++) {
        x0 = fmin(x0, f->x[i]);
        x1 = fmax(x1, f->x[i]);
        y0 = fmin(y0, f->y[i]);
        y1 = fmax(y1, f->y[i]);
    }
    x0 = fmin(x0, -s->hx) - 5;
    x1 = fmax(x1, s->hx) + 5;
    y0 = fmin(y0, -s->hy) - 5;
    y1 = fmax(y1, s->top) + 5;
    view v = make_view(x0, y0, x1, y1, 1200, 900);
    cairo_surface_t *surf;
    cairo_t *cr = page(&v, &surf);
    double sc = v.pw / (v.x1 - v.x0);
    for (size_t i = 0; i < f->n; i++) {
        double r, g, b;
        if (f->flags[i] & GJ_GRAIN_FROZEN) {
            r = 0.9, g = 0.1, b = 0.1;
        } else {
            colour(hypot(f->vx[i], f->vy[i]) / s->u0, &r, &g, &b);
        }
        cairo_set_source_rgb(cr, r, g, b);
        cairo_new_path(cr);
        cairo_arc(cr, vx_(&v, f->x[i]), vy_(&v, f->y[i]), fmax(f->r[i] * sc, 0.6), 0, 2 * PI);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
    draw_target(cr, &v, s);
    cairo_fill(cr);
    /* the cone's cut, dashed */
    double dash = 6;
    cairo_set_dash(cr, &dash, 1, 0);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_set_line_width(cr, 1);
    if (!s->lateral) {
        cairo_move_to(cr, v.px, vy_(&v, s->cut_y));
        cairo_line_to(cr, v.px + v.pw, vy_(&v, s->cut_y));
    } else {
        cairo_move_to(cr, vx_(&v, -s->cut_dx), v.py);
        cairo_line_to(cr, vx_(&v, -s->cut_dx), v.py + v.ph);
        cairo_move_to(cr, vx_(&v, s->cut_dx), v.py);
        cairo_line_to(cr, vx_(&v, s->cut_dx), v.py + v.ph);
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, NULL, 0, 0);
    draw_axes(cr, &v);
    /* scale bar: one jet width */
    double bx = v.px + 10, by = v.py + v.ph - 14;
    cairo_set_line_width(cr, 3);
    cairo_move_to(cr, bx, by);
    cairo_line_to(cr, bx + s->dj * sc, by);
    cairo_stroke(cr);
    char buf[160];
    snprintf(buf, sizeof buf, "D_j = %g radii", s->dj);
    draw_text(cr, bx, by - 6, 11, buf);
    draw_colourbar(cr, v.px + v.pw + 30, v.py + 20, fmin(300, v.ph - 40), 1.0, "|v| / U0");
    swatch(cr, v.px + v.pw + 30, v.py + fmin(300, v.ph - 40) + 45, 0.9, 0.1, "frozen");
    swatch(cr, v.px + v.pw + 30, v.py + fmin(300, v.ph - 40) + 65, 0.35, 0.35, "target");
    draw_text(cr, v.px + v.pw + 30, v.py + fmin(300, v.ph - 40) + 96, 11, "- - cone cut");
    draw_text(cr, 10, 22, 14, title);
    snprintf(buf, sizeof buf, "snapshot at t = %.1f: %zu grains, coloured by speed", t, f->n);
    draw_text(cr, 10, 42, 12, buf);
    return png_finish(surf, cr, path);
}

static int picture_l1(const char *path, const double *l1, const scene *s, const char *title,
                      double height)
{
    view v = make_view(s->fx0, s->fy0, s->fx1, s->fy1, 900, 800);
    cairo_surface_t *surf;
    cairo_t *cr = page(&v, &surf);
    double vmax = 1.0; /* |vx| + |vy| of a deflected sheet exceeds U0 */
    for (size_t c = 0; c < (size_t)s->fnx * (size_t)s->fny; c++)
        if (isfinite(l1[c])) vmax = fmax(vmax, l1[c] / s->u0);
    vmax = ceil(vmax * 10) / 10;
    double cw = (s->fx1 - s->fx0) / s->fnx, ch = (s->fy1 - s->fy0) / s->fny;
    for (int j = 0; j < s->fny; j++)
        for (int i = 0; i < s->fnx; i++) {
            double val = l1[(size_t)j * (size_t)s->fnx + (size_t)i], r = 0.85, g = 0.85, b = 0.85;
            if (isfinite(val)) colour(val / s->u0 / vmax, &r, &g, &b);
            cairo_set_source_rgb(cr, r, g, b);
            double X0 = vx_(&v, s->fx0 + i * cw), Y0 = vy_(&v, s->fy0 + (j + 1) * ch);
            cairo_rectangle(cr, X0, Y0, vx_(&v, s->fx0 + (i + 1) * cw) - X0 + 0.5,
                            vy_(&v, s->fy0 + j * ch) - Y0 + 0.5);
            cairo_fill(cr);
        }
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_set_line_width(cr, 2);
    draw_target(cr, &v, s);
    cairo_stroke(cr);
    if (isfinite(height) && height > 0) {
        double dash = 5;
        cairo_set_dash(cr, &dash, 1, 0);
        cairo_move_to(cr, vx_(&v, -s->hx), vy_(&v, s->top + height));
        cairo_line_to(cr, vx_(&v, s->hx), vy_(&v, s->top + height));
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
    }
    draw_axes(cr, &v);
    draw_colourbar(cr, v.px + v.pw + 30, v.py + 20, fmin(300, v.ph - 40), vmax,
                   "(|vx|+|vy|) / U0");
    cairo_set_source_rgb(cr, 0, 0, 0);
    draw_text(cr, v.px + v.pw + 20, v.py + fmin(300, v.ph - 40) + 50, 11, "grey: no grains");
    if (isfinite(height) && height > 0)
        draw_text(cr, v.px + v.pw + 20, v.py + fmin(300, v.ph - 40) + 68, 11, "- - deadzone top");
    draw_text(cr, 10, 22, 14, title);
    draw_text(cr, 10, 42, 12, "L1 norm of the time-averaged velocity over the measurement windows");
    return png_finish(surf, cr, path);
}
/* The scene from the experiment's results (impact.h). */
static void read_scene(gj_impact *imp, scene *s)
{
    static const char *const names[] = {"target_width", "target_height", "target_top_y",
                                        "jet_width", "cone_mode_lateral", "cut_y", "cut_dx",
                                        "field_x_min", "field_x_max", "field_y_min",
                                        "field_y_max", "field_nx", "field_ny"};
    double *dst[] = {&s->hx,  &s->hy,  &s->top, &s->dj,  &s->lateral, &s->cut_y, &s->cut_dx,
                     &s->fx0, &s->fx1, &s->fy0, &s->fy1, &s->fnx,     &s->fny};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) gj_impact_result(imp, names[k], dst[k]);
    s->hx /= 2;
    s->hy /= 2;
    gj_impact_get(imp, "target", &s->shape);
    gj_impact_get(imp, "u0", &s->u0);
}

int jet_pictures(gj_impact *imp, const char *dir, const char *title)
{
    scene s;
    read_scene(imp, &s);
    gj_grains *g;
    gj_field *fd;
    gj_impact_grains(imp, &g);
    gj_impact_field(imp, &fd);
    frame f = {0};
    gj_grains_count(g, &f.n);
    const size_t n = f.n ? f.n : 1, ncell = (size_t)s.fnx * (size_t)s.fny;
    double *buf = malloc((5 * n + ncell) * sizeof *buf), t, steady = 0, height = NAN;
    f.flags = malloc(n * sizeof *f.flags);
    char *snap = jet_path(dir, "snapshot.png"), *l1 = jet_path(dir, "l1_map.png");
    int rc = buf && f.flags && snap && l1 ? 0 : -1;
    if (rc == 0) {
        double **arr[] = {&f.x, &f.y, &f.vx, &f.vy, &f.r};
        const int fields[] = {GJ_COLUMN_X, GJ_COLUMN_Y, GJ_COLUMN_VX, GJ_COLUMN_VY, GJ_COLUMN_R};
        for (int k = 0; k < 5; k++) {
            *arr[k] = buf + (size_t)k * n;
            if (f.n) gj_grains_get_column(g, fields[k], f.n, *arr[k]);
        }
        if (f.n) gj_grains_get_flags(g, f.n, f.flags);
        gj_impact_result(imp, "time", &t);
        gj_impact_result(imp, "steady_reached", &steady);
        gj_impact_result(imp, "deadzone_height", &height);
        rc = picture_snapshot(snap, &f, &s, title, t);
    } else {
        fprintf(stderr, PROG ": out of memory for the pictures\n");
    }
    if (rc == 0 && steady)
        rc = gj_field_result(fd, "speed_l1", ncell, buf + 5 * n) == GJ_OK
                 ? picture_l1(l1, buf + 5 * n, &s, title, height)
                 : -1;
    free(buf);
    free(f.flags);
    free(snap);
    free(l1);
    /* drop cairo's and fontconfig's caches of the text's fonts, so that a
     * leak checker sees only real leaks */
    cairo_debug_reset_static_data();
#ifdef GJ_HAVE_FONTCONFIG
    FcFini();
#endif
    return rc == 0 ? 1 : -1;
}
#else
int jet_pictures(gj_impact *imp, const char *dir, const char *title)
{
    (void)imp, (void)dir, (void)title;
    return 0;
}
#endif
