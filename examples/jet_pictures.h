/* granjet-jet's pictures (cairo, optional): snapshot.png (the grains at the
 * end) and l1_map.png (the time-averaged L1 speed, the deadzone's top). */
#ifndef JET_PICTURES_H
#define JET_PICTURES_H

#include <granjet/granjet.h>

/* Writes them into dir (l1_map.png once steady), atomically: 1 if written,
 * 0 if built without cairo, -1 on failure (the message on stderr). */
int jet_pictures(gj_impact *imp, const char *dir, const char *title);

/* dir/name, malloc'ed (NULL when out of memory). */
char *jet_path(const char *dir, const char *name);

#endif
