/**
 * @file granjet.h
 * @brief Umbrella header: includes every public libgranjet header.
 *
 * @code
 * #include <granjet/granjet.h>
 * @endcode
 * and link with `pkg-config --cflags --libs granjet`.
 */
#ifndef GRANJET_GRANJET_H
#define GRANJET_GRANJET_H

#include "granjet/version.h"
#include "granjet/common.h"
#include "granjet/dissipation.h"
#include "granjet/pb.h"
#include "granjet/fit.h"
#include "granjet/euler.h"
#include "granjet/cone.h"
#include "granjet/field.h"
#include "granjet/corr.h"
#include "granjet/bhist.h"
#include "granjet/stepper.h"
#include "granjet/boundary.h"
#include "granjet/grains.h"
#include "granjet/jet.h"
#include "granjet/target.h"
#include "granjet/vtk.h"
#include "granjet/file.h"
#include "granjet/checkpoint.h"
#include "granjet/impact.h"

#endif
