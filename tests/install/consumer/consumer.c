/* Built against an installed libgranjet with pkg-config only. */
#include <granjet/granjet.h>
#include <stdio.h>
#include <string.h>

int main(void)
{
    if (gj_version_number() != GJ_VERSION_NUMBER) {
        fprintf(stderr, "header %s but library %s\n", GJ_VERSION_STRING, gj_version_string());
        return 1;
    }
    gj_pb *pb = NULL;
    if (gj_pb_create(&pb) != GJ_OK) return 1;
    double p = 0;
    if (gj_pb_set(pb, "lambda", 2.0) != GJ_OK || gj_pb_bin(pb, 0.0, 1.0, &p) != GJ_OK) return 1;
    gj_pb_destroy(pb);
    printf("granjet %s from C: P[0,1] = %.15f\n", gj_version_string(), p);
    return p > 0.999999999999 && p < 1.000000000001 ? 0 : 1;
}
