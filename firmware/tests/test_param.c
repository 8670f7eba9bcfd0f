/*
 * test_param.c - the parameter registry: registration rules, typed get/set by ID with range
 * checks, defaults, and the storage image (round trip, refusal of foreign or damaged images).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "param.h"
#include "test_platform.h"
#include "wire.h"

static uint16_t gain_u16;
static int16_t offset_i16;
static int8_t trim_i8;
static uint8_t enabled;
static float kp;
static uint32_t build_u32;
static int32_t big_i32;

#define PERSIST PARAM_FLAG_PERSISTENT
static const param_def_t p_gain =
    PARAM_U16("test.gain", gain_u16, 10, 1000, 100, PERSIST, "ms", "gain");
static const param_def_t p_offset =
    PARAM_I16("test.offset", offset_i16, -300, 300, -5, PERSIST, "mm", "o");
static const param_def_t p_trim =
    PARAM_I8("test.trim", trim_i8, -128, 127, 0, 0, "", "not persistent");
static const param_def_t p_enabled = PARAM_BOOL("test.enabled", enabled, 1, PERSIST, "");
static const param_def_t p_kp = PARAM_F32("test.kp", kp, -2.0f, 8.5f, 1.25f, PERSIST, "", "");
static const param_def_t p_build =
    PARAM_U32("test.build", build_u32, 0, 0xFFFFFFFFu, 77, PARAM_FLAG_READ_ONLY, "", "");
static const param_def_t p_big =
    PARAM_I32("test.big", big_i32, INT32_MIN, INT32_MAX, -2000000000, PERSIST, "", "");

static int setup(void **state)
{
    (void)state;
    tp_reset();
    fw_platform_install(tp_platform());
    param_init();
    gain_u16 = 0;
    offset_i16 = 0;
    trim_i8 = 0;
    enabled = 0;
    kp = 0;
    build_u32 = 0;
    big_i32 = 0;
    return 0;
}

static void register_all(void)
{
    assert_int_equal(param_register(&p_gain), 0);
    assert_int_equal(param_register(&p_offset), 1);
    assert_int_equal(param_register(&p_trim), 2);
    assert_int_equal(param_register(&p_enabled), 3);
    assert_int_equal(param_register(&p_kp), 4);
    assert_int_equal(param_register(&p_build), 5);
    assert_int_equal(param_register(&p_big), 6);
}

static fw_status_t set_u16(uint16_t id, uint16_t v)
{
    uint8_t b[2];
    wire_put_u16(b, v);
    return param_set(id, b);
}

static fw_status_t set_f32(uint16_t id, float f)
{
    uint8_t b[4];
    uint32_t bits;
    memcpy(&bits, &f, 4);
    wire_put_u32(b, bits);
    return param_set(id, b);
}

static void test_register_sets_defaults_and_ids(void **state)
{
    uint8_t out[4];
    (void)state;
    register_all();
    assert_int_equal(param_count(), 7);
    assert_int_equal(gain_u16, 100);
    assert_int_equal(offset_i16, -5);
    assert_int_equal(enabled, 1);
    assert_true(kp == 1.25f);
    assert_int_equal(build_u32, 77);
    assert_int_equal(param_find("test.kp"), 4);
    assert_int_equal(param_find("test.nope"), PARAM_NO_ID);
    assert_ptr_equal(param_def(1), &p_offset);
    assert_null(param_def(7));
    assert_int_equal(param_get(1, out), FW_OK);
    assert_int_equal(out[0], 0xFB); /* -5 little-endian */
    assert_int_equal(out[1], 0xFF);
    assert_int_equal(param_get(7, out), FW_E_UNKNOWN_PARAM);
}

/* The one-line macros fill every field by name, with the value member of the type. */
static void test_macros_fill_every_field(void **state)
{
    static uint8_t flag;
    static int16_t level;
    static float gain;
    static const param_def_t defs[] = {
        PARAM_BOOL("m.flag", flag, 1, PARAM_FLAG_PERSISTENT, "a flag"),
        PARAM_I16("m.level", level, -40, 60, -7, PARAM_FLAG_READ_ONLY, "deg", "a level"),
        PARAM_F32("m.gain", gain, -0.5f, 2.5f, 0.25f, 0, "1/s", "a gain"),
    };
    (void)state;
    assert_string_equal(defs[0].name, "m.flag");
    assert_int_equal(defs[0].type, PARAM_BOOL);
    assert_int_equal(defs[0].flags, PARAM_FLAG_PERSISTENT);
    assert_string_equal(defs[0].unit, "");
    assert_string_equal(defs[0].description, "a flag");
    assert_int_equal(defs[0].min.u, 0);
    assert_int_equal(defs[0].max.u, 1);
    assert_int_equal(defs[0].def.u, 1);
    assert_ptr_equal(defs[0].ptr, &flag);
    assert_int_equal(defs[1].type, PARAM_I16);
    assert_int_equal(defs[1].flags, PARAM_FLAG_READ_ONLY);
    assert_string_equal(defs[1].unit, "deg");
    assert_int_equal(defs[1].min.i, -40);
    assert_int_equal(defs[1].max.i, 60);
    assert_int_equal(defs[1].def.i, -7);
    assert_ptr_equal(defs[1].ptr, &level);
    assert_int_equal(defs[2].type, PARAM_F32);
    assert_true(defs[2].min.f == -0.5f && defs[2].max.f == 2.5f && defs[2].def.f == 0.25f);
    assert_ptr_equal(defs[2].ptr, &gain);
    assert_int_equal(PARAM_REGISTER_TABLE(defs), 0u);
    assert_int_equal(level, -7);
}

/* Broken definitions; those no macro can produce (a variable of another type, none at all, a
 * type that does not exist) are written out field by field. */
static void test_register_refuses_bad_definitions(void **state)
{
    static uint16_t x;
    const param_def_t dup = PARAM_U16("test.gain", x, 0, 5, 0, 0, "", "");
    const param_def_t inverted = PARAM_U16("t.inv", x, 9, 5, 6, 0, "", "");
    const param_def_t def_out = PARAM_U16("t.out", x, 0, 5, 6, 0, "", "");
    const param_def_t too_wide = {"t.w", PARAM_U8, 0, "", "", {.u = 0}, {.u = 300}, {.u = 0}, &x};
    const param_def_t no_ptr = {"t.p", PARAM_U16, 0, "", "", {.u = 0}, {.u = 5}, {.u = 0}, NULL};
    const param_def_t no_name = PARAM_U16("", x, 0, 5, 0, 0, "", "");
    const param_def_t bad_type = {"t.t", (param_type_t)8, 0, "", "", {.u = 0}, {.u = 5}, {.u = 0},
                                  &x};
    (void)state;
    register_all();
    x = 1234;
    assert_int_equal(param_register(&dup), PARAM_NO_ID);
    assert_int_equal(param_register(&inverted), PARAM_NO_ID);
    assert_int_equal(param_register(&def_out), PARAM_NO_ID);
    assert_int_equal(param_register(&too_wide), PARAM_NO_ID);
    assert_int_equal(param_register(&no_ptr), PARAM_NO_ID);
    assert_int_equal(param_register(&no_name), PARAM_NO_ID);
    assert_int_equal(param_register(&bad_type), PARAM_NO_ID);
    assert_int_equal(param_count(), 7);
    assert_int_equal(x, 1234); /* a refused definition does not touch its global */
}

static void test_a_table_registers_and_counts_its_refusals(void **state)
{
    static uint16_t a, b;
    const param_def_t table[] = {
        PARAM_U16("t.a", a, 0, 5, 3, 0, "", ""),
        PARAM_U16("t.a", b, 0, 5, 4, 0, "", ""), /* name taken */
        PARAM_U16("t.b", b, 0, 5, 2, 0, "", ""),
    };
    (void)state;
    assert_int_equal(PARAM_REGISTER_TABLE(table), 1u);
    assert_int_equal(param_count(), 2);
    assert_int_equal(a, 3);
    assert_int_equal(b, 2);
}

static void test_registry_full(void **state)
{
    static uint8_t vars[FW_PARAM_MAX + 1];
    static param_def_t defs[FW_PARAM_MAX + 1];
    static char names[FW_PARAM_MAX + 1][16];
    unsigned i;
    (void)state;
    for (i = 0; i <= FW_PARAM_MAX; i++) {
        snprintf(names[i], sizeof names[i], "fill.%u", i);
        defs[i] = (param_def_t)PARAM_U8(names[i], vars[i], 0, 9, 3, 0, "", "");
    }
    for (i = 0; i < FW_PARAM_MAX; i++) {
        assert_int_equal(param_register(&defs[i]), i);
    }
    assert_int_equal(param_register(&defs[FW_PARAM_MAX]), PARAM_NO_ID);
    assert_int_equal(vars[FW_PARAM_MAX], 0);
}

static void test_set_checks_range_type_and_flags(void **state)
{
    uint8_t b[4];
    (void)state;
    register_all();

    assert_int_equal(set_u16(0, 1000), FW_OK);
    assert_int_equal(gain_u16, 1000);
    assert_int_equal(set_u16(0, 1001), FW_E_BAD_VALUE);
    assert_int_equal(set_u16(0, 9), FW_E_BAD_VALUE);
    assert_int_equal(gain_u16, 1000);

    wire_put_u16(b, (uint16_t)-300);
    assert_int_equal(param_set(1, b), FW_OK);
    assert_int_equal(offset_i16, -300);
    wire_put_u16(b, (uint16_t)-301);
    assert_int_equal(param_set(1, b), FW_E_BAD_VALUE);
    assert_int_equal(offset_i16, -300);

    b[0] = 0x80; /* -128 */
    assert_int_equal(param_set(2, b), FW_OK);
    assert_int_equal(trim_i8, -128);

    b[0] = 2;
    assert_int_equal(param_set(3, b), FW_E_BAD_VALUE);
    b[0] = 0;
    assert_int_equal(param_set(3, b), FW_OK);
    assert_int_equal(enabled, 0);

    assert_int_equal(set_f32(4, 8.5f), FW_OK);
    assert_true(kp == 8.5f);
    assert_int_equal(set_f32(4, 8.51f), FW_E_BAD_VALUE);
    assert_int_equal(set_f32(4, NAN), FW_E_BAD_VALUE);
    assert_int_equal(set_f32(4, -INFINITY), FW_E_BAD_VALUE);
    assert_true(kp == 8.5f);

    wire_put_u32(b, 5);
    assert_int_equal(param_set(5, b), FW_E_READ_ONLY);
    assert_int_equal(build_u32, 77);

    wire_put_u32(b, 0x80000000u);
    assert_int_equal(param_set(6, b), FW_OK);
    assert_int_equal(big_i32, INT32_MIN);
    assert_int_equal(param_get(6, b), FW_OK);
    assert_int_equal(wire_get_u32(b), 0x80000000u);

    assert_int_equal(set_u16(7, 1), FW_E_UNKNOWN_PARAM);
    assert_true(tp_locks_taken > 0);
    assert_int_equal(tp_lock_depth, 0);
}

static void test_defaults(void **state)
{
    (void)state;
    register_all();
    assert_int_equal(set_u16(0, 500), FW_OK);
    assert_int_equal(set_f32(4, -1.0f), FW_OK);
    param_defaults();
    assert_int_equal(gain_u16, 100);
    assert_true(kp == 1.25f);
}

static void test_save_load_round_trip(void **state)
{
    uint8_t b[1] = {42};
    (void)state;
    register_all();
    assert_int_equal(set_u16(0, 321), FW_OK);
    assert_int_equal(set_f32(4, -1.5f), FW_OK);
    assert_int_equal(param_set(2, b), FW_OK); /* trim is not persistent */
    assert_int_equal(param_save(), FW_OK);
    assert_int_equal(tp_storage_writes, 1);

    param_defaults();
    b[0] = 7;
    assert_int_equal(param_set(2, b), FW_OK);
    assert_int_equal(gain_u16, 100);
    assert_int_equal(param_load(), FW_OK);
    assert_int_equal(gain_u16, 321);
    assert_true(kp == -1.5f);
    assert_int_equal(offset_i16, -5);
    assert_int_equal(big_i32, -2000000000);
    assert_int_equal(trim_i8, 7); /* untouched by load */
}

static void test_load_refuses_erased_damaged_and_failing_storage(void **state)
{
    (void)state;
    register_all();
    assert_int_equal(param_load(), FW_E_STORAGE_ERROR); /* erased */

    assert_int_equal(set_u16(0, 222), FW_OK);
    assert_int_equal(param_save(), FW_OK);
    assert_int_equal(set_u16(0, 333), FW_OK);
    tp_storage[12] ^= 0x01; /* the first value byte */
    assert_int_equal(param_load(), FW_E_STORAGE_ERROR);
    assert_int_equal(gain_u16, 333);
    tp_storage[12] ^= 0x01;
    assert_int_equal(param_load(), FW_OK);
    assert_int_equal(gain_u16, 222);

    tp_storage_fail = 1;
    assert_int_equal(param_save(), FW_E_STORAGE_ERROR);
    assert_int_equal(param_load(), FW_E_STORAGE_ERROR);
}

static void test_image_from_other_parameter_set_refused(void **state)
{
    static uint16_t other;
    static int16_t other_i16;
    const param_def_t renamed = PARAM_U16("test.gain2", other, 10, 1000, 100, PERSIST, "", "");
    const param_def_t retyped = PARAM_I16("test.gain", other_i16, 10, 1000, 100, PERSIST, "", "");
    (void)state;
    register_all();
    assert_int_equal(set_u16(0, 999), FW_OK);
    assert_int_equal(param_save(), FW_OK);

    /* Same count and sizes, one name differs. */
    fw_platform_install(tp_platform());
    param_init();
    assert_int_equal(param_register(&renamed), 0);
    assert_int_equal(param_register(&p_offset), 1);
    assert_int_equal(param_register(&p_trim), 2);
    assert_int_equal(param_register(&p_enabled), 3);
    assert_int_equal(param_register(&p_kp), 4);
    assert_int_equal(param_register(&p_build), 5);
    assert_int_equal(param_register(&p_big), 6);
    assert_int_equal(param_load(), FW_E_STORAGE_ERROR);
    assert_int_equal(other, 100);

    /* Same names, one type differs (same size, so only the hash can tell). */
    fw_platform_install(tp_platform());
    param_init();
    assert_int_equal(param_register(&retyped), 0);
    assert_int_equal(param_register(&p_offset), 1);
    assert_int_equal(param_register(&p_trim), 2);
    assert_int_equal(param_register(&p_enabled), 3);
    assert_int_equal(param_register(&p_kp), 4);
    assert_int_equal(param_register(&p_build), 5);
    assert_int_equal(param_register(&p_big), 6);
    assert_int_equal(param_load(), FW_E_STORAGE_ERROR);

    /* One parameter fewer. */
    fw_platform_install(tp_platform());
    param_init();
    register_all();
    fw_platform_install(tp_platform());
    param_init();
    assert_int_equal(param_register(&p_gain), 0);
    assert_int_equal(param_load(), FW_E_STORAGE_ERROR);
    assert_int_equal(gain_u16, 100);
}

static void test_image_value_outside_new_range_refused(void **state)
{
    static uint16_t g;
    const param_def_t wide = PARAM_U16("x.g", g, 0, 100, 1, PERSIST, "", "");
    const param_def_t narrow = PARAM_U16("x.g", g, 0, 50, 1, PERSIST, "", "");
    (void)state;
    assert_int_equal(param_register(&wide), 0);
    assert_int_equal(set_u16(0, 90), FW_OK);
    assert_int_equal(param_save(), FW_OK);
    fw_platform_install(tp_platform());
    param_init();
    assert_int_equal(param_register(&narrow), 0);
    assert_int_equal(param_load(), FW_E_STORAGE_ERROR);
    assert_int_equal(g, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_register_sets_defaults_and_ids, setup),
        cmocka_unit_test_setup(test_macros_fill_every_field, setup),
        cmocka_unit_test_setup(test_register_refuses_bad_definitions, setup),
        cmocka_unit_test_setup(test_a_table_registers_and_counts_its_refusals, setup),
        cmocka_unit_test_setup(test_registry_full, setup),
        cmocka_unit_test_setup(test_set_checks_range_type_and_flags, setup),
        cmocka_unit_test_setup(test_defaults, setup),
        cmocka_unit_test_setup(test_save_load_round_trip, setup),
        cmocka_unit_test_setup(test_load_refuses_erased_damaged_and_failing_storage, setup),
        cmocka_unit_test_setup(test_image_from_other_parameter_set_refused, setup),
        cmocka_unit_test_setup(test_image_value_outside_new_range_refused, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
