/* LD_PRELOAD shim that turns off expat's "reparse deferral" in every parser
 * a program creates. Used by tools/paraview-check.sh, and usable as it is
 * with an installed ParaView:
 *
 *   cc -O2 -shared -fPIC -o expat_nodefer.so tools/expat_nodefer.c -ldl
 *   LD_PRELOAD=$PWD/expat_nodefer.so paraview results/jet.pvd
 *
 * Why: expat 2.6.0 (and Debian 12's expat from 2.5.0-1+deb12u2 on, which
 * backports the fix for CVE-2023-52425) defers reparsing an incomplete token
 * until more input arrives. VTK's XML data parser (the one in ParaView 5.11
 * here) hands expat a file only up to its `<AppendedData>` tag and ends the
 * document there itself; with deferral on that breaks, expat reaches the raw
 * bytes behind the tag and every appended-raw file -- ours and VTK's own
 * alike -- fails with "not well-formed (invalid token)" (VTK issue 19258).
 * Turning deferral off in each parser (expat >= 2.6 API) restores the old
 * behaviour. Only the parser's buffering changes; what it accepts does not. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stddef.h>

typedef void *XML_Parser;

XML_Parser XML_ParserCreate(const char *encoding)
{
    static XML_Parser (*create)(const char *);
    static unsigned char (*set_deferral)(XML_Parser, unsigned char);
    if (create == NULL) {
        /* dlopen, not RTLD_NEXT: in programs that load expat only through a
         * dlopen()ed library (Mesa's driver in Xvfb) RTLD_NEXT finds none. */
        void *lib = dlopen("libexpat.so.1", RTLD_NOW | RTLD_GLOBAL);
        if (lib == NULL) return NULL;
        create = (XML_Parser(*)(const char *))dlsym(lib, "XML_ParserCreate");
        set_deferral = (unsigned char (*)(XML_Parser, unsigned char))dlsym(
            lib, "XML_SetReparseDeferralEnabled"); /* NULL before 2.6.0: nothing to do */
        if (create == NULL) return NULL;
    }
    XML_Parser parser = create(encoding);
    if (parser != NULL && set_deferral != NULL) set_deferral(parser, 0);
    return parser;
}
