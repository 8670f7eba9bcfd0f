/*
 * param.h - the parameter registry: typed, range-checked tunables addressed by ID.
 *
 * A module describes each tunable once, in a const param_def_t next to the global that backs
 * it, and registers it at init; the registry hands out IDs in registration order. The PC reads
 * and writes parameters by ID (PARAM_* commands), and the persistent ones are saved to the
 * platform's storage as one image: magic, version, count, a hash of the persistent parameters'
 * names and types (so an image written by a build with a different parameter set is refused
 * rather than misread), the values, and a CRC.
 */
#ifndef PARAM_H
#define PARAM_H

#include <stddef.h>
#include <stdint.h>

#include "fw_errors.h"
#include "fw_platform.h"

typedef enum {
    PARAM_BOOL = 0,
    PARAM_U8 = 1,
    PARAM_I8 = 2,
    PARAM_U16 = 3,
    PARAM_I16 = 4,
    PARAM_U32 = 5,
    PARAM_I32 = 6,
    PARAM_F32 = 7
} param_type_t;

#define PARAM_TYPE_COUNT 8u

#define PARAM_FLAG_READ_ONLY 0x01u
#define PARAM_FLAG_PERSISTENT 0x02u

/* A value of any parameter type: bool and unsigned types use u, signed i, f32 f. */
typedef union {
    uint32_t u;
    int32_t i;
    float f;
} param_value_t;

typedef struct {
    const char *name;        /* dotted by module: "balance.ankle_pitch.kp" */
    param_type_t type;
    uint8_t flags;           /* PARAM_FLAG_* */
    const char *unit;        /* may be "" */
    const char *description;
    param_value_t min;
    param_value_t max;
    param_value_t def;
    void *ptr;               /* the global that holds the value, of the C type matching type */
} param_def_t;

/*
 * One definition per line: PARAM_F32(name, var, min, max, def, flags, unit, help) and its
 * siblings fill every field by name and take the address of var, which must have the C type
 * of the parameter (uint8_t for a bool): a float parameter over a uint16_t is a compile error
 * ("pointer type mismatch"), not a silent misread. PARAM_BOOL has no range and no unit. The
 * macros share their names with the type constants; only a following "(" makes one a macro.
 */
#define PARAM_TYPED_PTR_(ctype, var) ((void *)(1 ? &(var) : (ctype *)0))
#define PARAM_DEF_(ptype, ctype, field, nm, var, lo, hi, dflt, flg, un, help)                  \
    {.name = (nm), .type = (ptype), .flags = (flg), .unit = (un), .description = (help),      \
     .min = {.field = (lo)}, .max = {.field = (hi)}, .def = {.field = (dflt)},                 \
     .ptr = PARAM_TYPED_PTR_(ctype, var)}
#define PARAM_BOOL(nm, var, dflt, flg, help)                                                     \
    PARAM_DEF_(PARAM_BOOL, uint8_t, u, nm, var, 0u, 1u, dflt, flg, "", help)
#define PARAM_U8(nm, var, lo, hi, dflt, flg, un, help)                                          \
    PARAM_DEF_(PARAM_U8, uint8_t, u, nm, var, lo, hi, dflt, flg, un, help)
#define PARAM_I8(nm, var, lo, hi, dflt, flg, un, help)                                          \
    PARAM_DEF_(PARAM_I8, int8_t, i, nm, var, lo, hi, dflt, flg, un, help)
#define PARAM_U16(nm, var, lo, hi, dflt, flg, un, help)                                         \
    PARAM_DEF_(PARAM_U16, uint16_t, u, nm, var, lo, hi, dflt, flg, un, help)
#define PARAM_I16(nm, var, lo, hi, dflt, flg, un, help)                                         \
    PARAM_DEF_(PARAM_I16, int16_t, i, nm, var, lo, hi, dflt, flg, un, help)
#define PARAM_U32(nm, var, lo, hi, dflt, flg, un, help)                                         \
    PARAM_DEF_(PARAM_U32, uint32_t, u, nm, var, lo, hi, dflt, flg, un, help)
#define PARAM_I32(nm, var, lo, hi, dflt, flg, un, help)                                         \
    PARAM_DEF_(PARAM_I32, int32_t, i, nm, var, lo, hi, dflt, flg, un, help)
#define PARAM_F32(nm, var, lo, hi, dflt, flg, un, help)                                         \
    PARAM_DEF_(PARAM_F32, float, f, nm, var, lo, hi, dflt, flg, un, help)

#define PARAM_NO_ID 0xFFFFu

/* Image format version, bumped when the layout of the image (not the parameter set) changes. */
#define PARAM_IMAGE_VERSION 1u
#define PARAM_IMAGE_MAGIC 0x4D525048u /* "HPRM" little-endian */

/* Empty the registry; modules register again afterwards. */
void param_init(void);

/*
 * Register one parameter and set its global to the default. Returns its ID, or PARAM_NO_ID if
 * the registry is full, the name is taken, or the definition is inconsistent.
 */
uint16_t param_register(const param_def_t *def);

/* Register a module's table of count definitions; returns how many were refused. */
unsigned param_register_table(const param_def_t *defs, size_t count);
/* The same for a table (an array, not a pointer) in scope. */
#define PARAM_REGISTER_TABLE(table)                                                             \
    param_register_table((table), sizeof(table) / sizeof((table)[0]))

uint16_t param_count(void);
const param_def_t *param_def(uint16_t id);
uint16_t param_find(const char *name);

/* Size of a type's value on the wire: 1, 1, 1, 2, 2, 4, 4, 4 bytes. */
size_t param_type_size(param_type_t type);

/* Little-endian wire bytes of a value of the given type. */
void param_value_encode(param_type_t type, param_value_t value, uint8_t *out);

/* The current value of a parameter. */
param_value_t param_value(const param_def_t *def);

/* Current value as wire bytes into out (param_type_size bytes): FW_OK or FW_E_UNKNOWN_PARAM. */
fw_status_t param_get(uint16_t id, uint8_t *out);

/*
 * Set from wire bytes (param_type_size bytes): FW_OK, FW_E_UNKNOWN_PARAM, FW_E_READ_ONLY or
 * FW_E_BAD_VALUE (outside [min, max], NaN, or a bool other than 0/1); nothing changes on error.
 */
fw_status_t param_set(uint16_t id, const uint8_t *in);

/* Set every parameter (read-only ones too) back to its default. */
void param_defaults(void);

/* Write every persistent parameter to storage: FW_OK or FW_E_STORAGE_ERROR. */
fw_status_t param_save(void);

/* Restore the persistent parameters from storage, all or nothing: FW_OK or FW_E_STORAGE_ERROR. */
fw_status_t param_load(void);

#endif /* PARAM_H */
