#include "granjet/common.h"

GJ_API const char *gj_strerror(gj_status status)
{
    switch (status) {
    case GJ_OK: return "success";
    case GJ_ERR_NULL: return "a required pointer argument is NULL";
    case GJ_ERR_INVALID: return "an argument is outside its valid domain";
    case GJ_ERR_NOMEM: return "out of memory";
    case GJ_ERR_SIZE: return "a count is zero or too large, or a buffer is too small";
    case GJ_ERR_UNKNOWN_PARAM: return "no parameter, result or diagnostic of that name";
    case GJ_ERR_STATE: return "call not valid in the current state";
    case GJ_ERR_NUMERIC: return "a numerical method did not reach its tolerance";
    case GJ_ERR_RANGE: return "index out of range";
    case GJ_ERR_PARSE: return "text could not be parsed";
    case GJ_ERR_IO: return "a file could not be written";
    default: return "unknown status code";
    }
}

GJ_API const char *gj_status_name(gj_status status)
{
    switch (status) {
    case GJ_OK: return "GJ_OK";
    case GJ_ERR_NULL: return "GJ_ERR_NULL";
    case GJ_ERR_INVALID: return "GJ_ERR_INVALID";
    case GJ_ERR_NOMEM: return "GJ_ERR_NOMEM";
    case GJ_ERR_SIZE: return "GJ_ERR_SIZE";
    case GJ_ERR_UNKNOWN_PARAM: return "GJ_ERR_UNKNOWN_PARAM";
    case GJ_ERR_STATE: return "GJ_ERR_STATE";
    case GJ_ERR_NUMERIC: return "GJ_ERR_NUMERIC";
    case GJ_ERR_RANGE: return "GJ_ERR_RANGE";
    case GJ_ERR_PARSE: return "GJ_ERR_PARSE";
    case GJ_ERR_IO: return "GJ_ERR_IO";
    default: return NULL;
    }
}

GJ_API int gj_version_number(void)
{
    return GJ_VERSION_NUMBER;
}

GJ_API const char *gj_version_string(void)
{
    return GJ_VERSION_STRING;
}
