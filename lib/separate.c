/* Overlap removal at the position level; see separate.h. */
#include "separate.h"

#include <math.h>

/* Overlap of a pair over its smaller radius, and the push that removes the
 * part beyond slop. */
static double pair_overlap(const gj_cell_pair *p, const double *x, const double *y,
                           const double *r, double lx, double ly, double *ux, double *uy,
                           double *depth)
{
    double dx = gj_min_image(x[p->j] - x[p->i], lx), dy = gj_min_image(y[p->j] - y[p->i], ly);
    double d = sqrt(dx * dx + dy * dy), sum = r[p->i] + r[p->j];
    *depth = sum - d;
    if (d > 0.0) {
        *ux = dx / d;
        *uy = dy / d;
    } else { /* coincident centres: a fixed, documented direction */
        *ux = 1.0;
        *uy = 0.0;
    }
    return *depth / fmin(r[p->i], r[p->j]);
}

void gj_separate(const gj_cell_pair *pairs, size_t npairs, double *x, double *y, const double *r,
                 const double *inv_m, double lx, double ly, size_t max_passes, double slop,
                 gj_separate_stats *stats)
{
    size_t pass = 0;
    double worst = 0.0;
    for (; pass < max_passes; pass++) {
        worst = 0.0;
        for (size_t k = 0; k < npairs; k++) {
            const gj_cell_pair *p = &pairs[k];
            double ux, uy, depth;
            double rel = pair_overlap(p, x, y, r, lx, ly, &ux, &uy, &depth);
            worst = fmax(worst, rel);
            double excess = depth - slop * fmin(r[p->i], r[p->j]);
            double wi = inv_m[p->i], wj = inv_m[p->j], wsum = wi + wj;
            if (excess <= 0.0 || wsum == 0.0) continue;
            double si = excess * wi / wsum, sj = excess * wj / wsum;
            x[p->i] -= si * ux;
            y[p->i] -= si * uy;
            x[p->j] += sj * ux;
            y[p->j] += sj * uy;
        }
        if (worst <= slop) break;
    }
    if (stats != NULL) {
        double after = 0.0;
        for (size_t k = 0; k < npairs; k++) {
            double ux, uy, depth;
            after = fmax(after, pair_overlap(&pairs[k], x, y, r, lx, ly, &ux, &uy, &depth));
        }
        stats->passes = pass;
        stats->max_overlap = after;
    }
}
