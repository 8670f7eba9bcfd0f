/*
 * param.c - parameter registry, typed access and the storage image (see param.h).
 *
 * Values cross the wire as little-endian bytes and are converted with shifts and explicit sign
 * handling, never by casting buffers, so the code is the same on big-endian SuperH and on x86.
 */
#include "param.h"

#include <string.h>

#include "crc16.h"
#include "fw_config.h"
#include "wire.h"

typedef char param_float_is_32_bits[(sizeof(float) == 4u) ? 1 : -1];

#define IMAGE_HEADER_SIZE 12u
#define IMAGE_MAX (IMAGE_HEADER_SIZE + FW_PARAM_MAX * 4u + 2u)

static const param_def_t *param_table[FW_PARAM_MAX] FW_PROTECTED;
static uint16_t param_n FW_PROTECTED;
static uint8_t param_image[IMAGE_MAX];

void param_init(void)
{
    uint16_t i;
    for (i = 0; i < FW_PARAM_MAX; i++) {
        param_table[i] = 0;
    }
    param_n = 0;
}

size_t param_type_size(param_type_t type)
{
    switch (type) {
    case PARAM_BOOL:
    case PARAM_U8:
    case PARAM_I8:
        return 1;
    case PARAM_U16:
    case PARAM_I16:
        return 2;
    case PARAM_U32:
    case PARAM_I32:
    case PARAM_F32:
        return 4;
    default:
        return 0;
    }
}

static int is_signed(param_type_t type)
{
    return type == PARAM_I8 || type == PARAM_I16 || type == PARAM_I32;
}

/* Order two values of one type: -1, 0, 1. NaN never reaches here. */
static int compare(param_type_t type, param_value_t a, param_value_t b)
{
    if (type == PARAM_F32) {
        return a.f < b.f ? -1 : (a.f > b.f ? 1 : 0);
    }
    if (is_signed(type)) {
        return a.i < b.i ? -1 : (a.i > b.i ? 1 : 0);
    }
    return a.u < b.u ? -1 : (a.u > b.u ? 1 : 0);
}

static int is_nan(float f)
{
    return f != f;
}

/* Is v a value this parameter may hold? */
static int acceptable(const param_def_t *def, param_value_t v)
{
    if (def->type == PARAM_F32 && is_nan(v.f)) {
        return 0;
    }
    return compare(def->type, v, def->min) >= 0 && compare(def->type, v, def->max) <= 0;
}

param_value_t param_value(const param_def_t *def)
{
    param_value_t v;
    v.u = 0;
    switch (def->type) {
    case PARAM_BOOL:
    case PARAM_U8:
        v.u = *(const volatile uint8_t *)def->ptr;
        break;
    case PARAM_I8:
        v.i = *(const volatile int8_t *)def->ptr;
        break;
    case PARAM_U16:
        v.u = *(const volatile uint16_t *)def->ptr;
        break;
    case PARAM_I16:
        v.i = *(const volatile int16_t *)def->ptr;
        break;
    case PARAM_U32:
        v.u = *(const volatile uint32_t *)def->ptr;
        break;
    case PARAM_I32:
        v.i = *(const volatile int32_t *)def->ptr;
        break;
    case PARAM_F32:
        v.f = *(const volatile float *)def->ptr;
        break;
    default:
        break;
    }
    return v;
}

/* Store into the backing global; the caller holds the irq lock when the cycle may read it. */
static void store(const param_def_t *def, param_value_t v)
{
    switch (def->type) {
    case PARAM_BOOL:
    case PARAM_U8:
        *(volatile uint8_t *)def->ptr = (uint8_t)v.u;
        break;
    case PARAM_I8:
        *(volatile int8_t *)def->ptr = (int8_t)v.i;
        break;
    case PARAM_U16:
        *(volatile uint16_t *)def->ptr = (uint16_t)v.u;
        break;
    case PARAM_I16:
        *(volatile int16_t *)def->ptr = (int16_t)v.i;
        break;
    case PARAM_U32:
        *(volatile uint32_t *)def->ptr = v.u;
        break;
    case PARAM_I32:
        *(volatile int32_t *)def->ptr = v.i;
        break;
    case PARAM_F32:
        *(volatile float *)def->ptr = v.f;
        break;
    default:
        break;
    }
}

void param_value_encode(param_type_t type, param_value_t value, uint8_t *out)
{
    uint32_t bits;
    if (type == PARAM_F32) {
        memcpy(&bits, &value.f, sizeof bits);
    } else if (is_signed(type)) {
        bits = (uint32_t)value.i; /* two's complement modulo 2^32, well defined */
    } else {
        bits = value.u;
    }
    wire_put_uint(out, bits, param_type_size(type));
}

/* Sign-extend the low `bytes` bytes of raw without implementation-defined conversions. */
static int32_t sign_extend(uint32_t raw, size_t bytes)
{
    uint32_t sign = (uint32_t)1u << (8u * bytes - 1u);
    uint32_t magnitude_mask = sign - 1u;
    if (raw & sign) {
        /* -(2^(n-1)) + low bits, computed in signed arithmetic that cannot overflow. */
        return (int32_t)(raw & magnitude_mask) - (int32_t)(sign - 1u) - 1;
    }
    return (int32_t)(raw & magnitude_mask);
}

static param_value_t decode(param_type_t type, const uint8_t *in)
{
    param_value_t v;
    size_t n = param_type_size(type);
    uint32_t raw = (uint32_t)wire_get_uint(in, n);
    if (type == PARAM_F32) {
        memcpy(&v.f, &raw, sizeof raw);
    } else if (is_signed(type)) {
        v.i = sign_extend(raw, n);
    } else {
        v.u = raw;
    }
    return v;
}

uint16_t param_find(const char *name)
{
    uint16_t i;
    for (i = 0; i < param_n; i++) {
        if (strcmp(param_table[i]->name, name) == 0) {
            return i;
        }
    }
    return PARAM_NO_ID;
}

/* A value a type can represent at all: a u8 limit of 300 is a mistake in the definition. */
static int representable(param_type_t type, param_value_t v)
{
    switch (type) {
    case PARAM_BOOL:
        return v.u <= 1u;
    case PARAM_U8:
        return v.u <= 0xFFu;
    case PARAM_I8:
        return v.i >= -128 && v.i <= 127;
    case PARAM_U16:
        return v.u <= 0xFFFFu;
    case PARAM_I16:
        return v.i >= -32768 && v.i <= 32767;
    case PARAM_F32:
        return !is_nan(v.f);
    default:
        return 1;
    }
}

uint16_t param_register(const param_def_t *def)
{
    if (param_n >= FW_PARAM_MAX || def == 0 || def->ptr == 0 || def->name == 0 ||
        def->name[0] == '\0' || def->unit == 0 || def->description == 0 ||
        (unsigned)def->type >= PARAM_TYPE_COUNT) {
        return PARAM_NO_ID;
    }
    /* Names and texts travel with a u8 length prefix. */
    if (strlen(def->name) > 255u || strlen(def->unit) > 255u || strlen(def->description) > 255u) {
        return PARAM_NO_ID;
    }
    if (!representable(def->type, def->min) || !representable(def->type, def->max) ||
        !representable(def->type, def->def) || compare(def->type, def->min, def->max) > 0 ||
        !acceptable(def, def->def) || param_find(def->name) != PARAM_NO_ID) {
        return PARAM_NO_ID;
    }
    param_table[param_n] = def;
    store(def, def->def);
    return param_n++;
}

unsigned param_register_table(const param_def_t *defs, size_t count)
{
    unsigned refused = 0;
    size_t i;
    for (i = 0; i < count; i++) {
        refused += param_register(&defs[i]) == PARAM_NO_ID;
    }
    return refused;
}

uint16_t param_count(void)
{
    return param_n;
}

const param_def_t *param_def(uint16_t id)
{
    return id < param_n ? param_table[id] : 0;
}

fw_status_t param_get(uint16_t id, uint8_t *out)
{
    const param_def_t *def = param_def(id);
    if (def == 0) {
        return FW_E_UNKNOWN_PARAM;
    }
    param_value_encode(def->type, param_value(def), out);
    return FW_OK;
}

fw_status_t param_set(uint16_t id, const uint8_t *in)
{
    const param_def_t *def = param_def(id);
    param_value_t v;
    if (def == 0) {
        return FW_E_UNKNOWN_PARAM;
    }
    if (def->flags & PARAM_FLAG_READ_ONLY) {
        return FW_E_READ_ONLY;
    }
    v = decode(def->type, in);
    if (!acceptable(def, v)) {
        return FW_E_BAD_VALUE;
    }
    fw_platform_lock();
    store(def, v);
    fw_platform_unlock();
    return FW_OK;
}

void param_defaults(void)
{
    uint16_t i;
    fw_platform_lock();
    for (i = 0; i < param_n; i++) {
        store(param_table[i], param_table[i]->def);
    }
    fw_platform_unlock();
}

/* FNV-1a over the persistent parameters' names and types: the layout of an image. */
static uint32_t layout_hash(uint16_t *persistent_count, size_t *values_size)
{
    uint32_t h = 2166136261u;
    uint16_t i;
    const char *c;
    *persistent_count = 0;
    *values_size = 0;
    for (i = 0; i < param_n; i++) {
        const param_def_t *def = param_table[i];
        if (!(def->flags & PARAM_FLAG_PERSISTENT)) {
            continue;
        }
        for (c = def->name; *c; c++) {
            h = (h ^ (uint8_t)*c) * 16777619u;
        }
        h = (h ^ 0u) * 16777619u; /* the name's end, so "a.b"+"c" differs from "a"+"bc" */
        h = (h ^ (uint8_t)def->type) * 16777619u;
        (*persistent_count)++;
        *values_size += param_type_size(def->type);
    }
    return h;
}

fw_status_t param_save(void)
{
    uint16_t count;
    size_t values_size;
    uint32_t hash = layout_hash(&count, &values_size);
    size_t pos = IMAGE_HEADER_SIZE;
    uint16_t i;

    wire_put_u32(&param_image[0], PARAM_IMAGE_MAGIC);
    wire_put_u16(&param_image[4], PARAM_IMAGE_VERSION);
    wire_put_u16(&param_image[6], count);
    wire_put_u32(&param_image[8], hash);
    for (i = 0; i < param_n; i++) {
        const param_def_t *def = param_table[i];
        if (def->flags & PARAM_FLAG_PERSISTENT) {
            param_value_encode(def->type, param_value(def), &param_image[pos]);
            pos += param_type_size(def->type);
        }
    }
    wire_put_u16(&param_image[pos], crc16_compute(param_image, pos));
    pos += 2u;
    if (fw_platform()->storage_write == 0) {
        return FW_E_STORAGE_ERROR; /* a firmware without storage: nothing to save to */
    }
    return fw_platform()->storage_write(0, param_image, pos) == 0 ? FW_OK : FW_E_STORAGE_ERROR;
}

fw_status_t param_load(void)
{
    uint16_t count;
    size_t values_size;
    uint32_t hash = layout_hash(&count, &values_size);
    size_t total = IMAGE_HEADER_SIZE + values_size + 2u;
    size_t pos = IMAGE_HEADER_SIZE;
    uint16_t i;

    if (fw_platform()->storage_read == 0 ||
        fw_platform()->storage_read(0, param_image, IMAGE_HEADER_SIZE) != 0 ||
        wire_get_u32(&param_image[0]) != PARAM_IMAGE_MAGIC ||
        wire_get_u16(&param_image[4]) != PARAM_IMAGE_VERSION ||
        wire_get_u16(&param_image[6]) != count || wire_get_u32(&param_image[8]) != hash) {
        return FW_E_STORAGE_ERROR;
    }
    if (fw_platform()->storage_read(IMAGE_HEADER_SIZE, &param_image[IMAGE_HEADER_SIZE],
                                     total - IMAGE_HEADER_SIZE) != 0 ||
        crc16_compute(param_image, total - 2u) != wire_get_u16(&param_image[total - 2u])) {
        return FW_E_STORAGE_ERROR;
    }
    /* Check every value before changing any, so a bad image leaves the parameters intact. */
    for (i = 0; i < param_n; i++) {
        const param_def_t *def = param_table[i];
        if (def->flags & PARAM_FLAG_PERSISTENT) {
            if (!representable(def->type, decode(def->type, &param_image[pos])) ||
                !acceptable(def, decode(def->type, &param_image[pos]))) {
                return FW_E_STORAGE_ERROR;
            }
            pos += param_type_size(def->type);
        }
    }
    pos = IMAGE_HEADER_SIZE;
    fw_platform_lock();
    for (i = 0; i < param_n; i++) {
        const param_def_t *def = param_table[i];
        if (def->flags & PARAM_FLAG_PERSISTENT) {
            store(def, decode(def->type, &param_image[pos]));
            pos += param_type_size(def->type);
        }
    }
    fw_platform_unlock();
    return FW_OK;
}
