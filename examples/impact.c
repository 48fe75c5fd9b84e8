/* The granular jet impact from C: a jet of 20 grain diameters on a square
 * target of half its width, run to a steady state; prints Psi0 and A - B
 * and writes results.json and the CSV files into DIR (default: .). */
#include <granjet/granjet.h>
#include <stdio.h>

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : ".";
    gj_impact *imp;
    if (gj_impact_create(&imp) != GJ_OK) return 1;
    gj_impact_set(imp, "dj", 20);                /* jet width in grain diameters */
    gj_impact_set(imp, "chi", 0.5);              /* target width / jet width */
    gj_impact_set_text(imp, "rule", "stick");    /* grains touching the target stop */
    gj_impact_set(imp, "mu", 0.5);               /* grain friction */
    double psi, psi_sd, ab, ab_sd;
    if (gj_impact_run(imp, NULL, NULL) != GJ_OK ||
        gj_impact_result(imp, "psi0_deg_mean", &psi) != GJ_OK ||
        gj_impact_write_results(imp, dir) != GJ_OK) {
        fprintf(stderr, "impact: %s\n", gj_impact_errmsg(imp));
        gj_impact_destroy(imp);
        return 1;
    }
    gj_impact_result(imp, "psi0_deg_std", &psi_sd);
    gj_impact_result(imp, "a_minus_b_mean", &ab);
    gj_impact_result(imp, "a_minus_b_std", &ab_sd);
    printf("Psi0 = %.2f +- %.2f deg, A - B = %.4f +- %.4f\n", psi, psi_sd, ab, ab_sd);
    gj_impact_destroy(imp);
    return 0;
}
