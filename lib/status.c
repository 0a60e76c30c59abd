/*
 * status.c - the library's one error convention: names for zmp_status.
 */
#include "zmp.h"

#include <string.h>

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
    [ZMP_E_TOO_LONG] = "run or sum needs more samples than its bound",
    [ZMP_E_UNOBSERVABLE] = "the sensor set cannot observe the vehicle's state "
                           "(docs/observer.md: sensor sets)",
    [ZMP_E_BUSY] = "every MPC solver is in use",
};

const char *zmp_strerror(int status)
{
    if (status < 0 || status >= ZMP_STATUS_COUNT || !messages[status])
        return "unknown error";
    return messages[status];
}

size_t zmp_struct_size(const char *name)
{
#define S(type)                                                                                    \
    {                                                                                              \
#type, sizeof(type)                                                                        \
    }
    static const struct {
        const char *name;
        size_t size;
    } sizes[] = {
        S(zmp_error),         S(zmp_vehicle),         S(zmp_model),
        S(zmp_rows),          S(zmp_kinematics),      S(zmp_grid),
        S(zmp_table_config),  S(zmp_table),           S(zmp_speed_pos),
        S(zmp_profile),       S(zmp_guard_config),    S(zmp_guard),
        S(zmp_guard_out),     S(zmp_observer_config), S(zmp_observer_gains),
        S(zmp_observer),      S(zmp_scenario),        S(zmp_sim_sample),
        S(zmp_sim_config),    S(zmp_sim_summary),     S(zmp_search_config),
        S(zmp_search_result), S(zmp_mpc_config),      S(zmp_mpc_result),
        S(zmp_mpc),           S(zmp_speed_node),      S(zmp_stepper),
        S(zmp_input),         S(zmp_series_config),   S(zmp_brake_request),
    };
#undef S
    if (!name)
        return 0;
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
        if (strcmp(sizes[i].name, name) == 0)
            return sizes[i].size;
    return 0;
}
