/* File helpers shared by the tests that write files (vtk, checkpoint). */
#ifndef GJ_TESTS_FILES_H
#define GJ_TESTS_FILES_H

#include <dirent.h>
#include <string.h>

#include "gj_test.h"

/* Number of entries in dir (without . and ..). */
static inline size_t count_files(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) n++;
    closedir(d);
    return n;
}

#endif
