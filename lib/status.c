/*
 * status.c - the library's one error convention: names for zmp_status.
 */
#include "zmp.h"

static const char *const messages[ZMP_STATUS_COUNT] = {
    [ZMP_OK] = "success",
    [ZMP_E_INVAL] = "invalid argument",
    [ZMP_E_IO] = "cannot read file",
    [ZMP_E_SYNTAX] = "syntax error in vehicle file",
    [ZMP_E_MISSING_KEY] = "missing required key",
    [ZMP_E_UNKNOWN_KEY] = "unknown key or section",
    [ZMP_E_DUPLICATE_KEY] = "key given twice",
    [ZMP_E_NOT_NUMBER] = "value is not a finite number",
    [ZMP_E_RANGE] = "value out of range",
    [ZMP_E_INCONSISTENT] = "inconsistent values",
    [ZMP_E_SIGN] = "cornering stiffness has the wrong sign",
    [ZMP_E_SINGULAR] = "singular matrix",
    [ZMP_E_NOCONV] = "iteration did not converge",
    [ZMP_E_NOMEM] = "out of memory",
    [ZMP_E_OUT_OF_TABLE] = "outside the table's speed or horizon grid",
    [ZMP_E_TOO_LONG] = "run needs more samples than ZMP_SIM_MAX_SAMPLES",
};

const char *zmp_strerror(int status)
{
    if (status < 0 || status >= ZMP_STATUS_COUNT || !messages[status])
        return "unknown error";
    return messages[status];
}
