// The public headers must compile as C++ and link without name mangling.
#include <granjet/granjet.h>
#include <cstdio>
#include <memory>

int main()
{
    gj_pb *raw = nullptr;
    if (gj_pb_create(&raw) != GJ_OK) return 1;
    std::unique_ptr<gj_pb, void (*)(gj_pb *)> pb(raw, gj_pb_destroy);
    double density = 0;
    if (gj_pb_set(pb.get(), "lambda", 2.0) != GJ_OK) return 1;
    if (gj_pb_density(pb.get(), 0.0, &density) != GJ_OK) return 1;
    std::printf("granjet %s from C++: P(0) = %.15f\n", gj_version_string(), density);
    return density > 0.6366197 && density < 0.6366198 ? 0 : 1;  // 2/pi
}
