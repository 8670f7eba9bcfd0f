/*
 * test_mem.c - bounds checks of memory access: inside, straddling either edge, wrap-around of
 * addr + len, read-only regions, addresses wider than a pointer, and masked writes.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "mem.h"
#include "test_platform.h"

static uint64_t ram;
static uint64_t rom;

static int setup(void **state)
{
    (void)state;
    tp_reset();
    fw_platform_install(tp_platform());
    assert_int_equal(mem_init(), 2);
    ram = (uint64_t)(uintptr_t)tp_ram;
    rom = (uint64_t)(uintptr_t)tp_rom;
    return 0;
}

static void test_inside_and_edges(void **state)
{
    (void)state;
    assert_true(mem_range_ok(ram, 1, FW_MEM_READABLE));
    assert_true(mem_range_ok(ram, TP_RAM_SIZE, FW_MEM_READABLE | FW_MEM_WRITABLE));
    assert_true(mem_range_ok(ram + TP_RAM_SIZE - 1, 1, FW_MEM_WRITABLE));
    /* Straddling the end or the start. */
    assert_false(mem_range_ok(ram + TP_RAM_SIZE - 1, 2, FW_MEM_READABLE));
    assert_false(mem_range_ok(ram, TP_RAM_SIZE + 1, FW_MEM_READABLE));
    assert_false(mem_range_ok(ram - 1, 2, FW_MEM_READABLE));
    assert_false(mem_range_ok(ram + TP_RAM_SIZE, 1, FW_MEM_READABLE));
    /* Empty ranges are refused. */
    assert_false(mem_range_ok(ram, 0, FW_MEM_READABLE));
}

extern const uint8_t __start_fw_protected[];
extern const uint8_t __stop_fw_protected[];

static void test_protected_section_bounds(void **state)
{
    uint64_t start = (uint64_t)(uintptr_t)__start_fw_protected;
    uint64_t end = (uint64_t)(uintptr_t)__stop_fw_protected;
    (void)state;
    assert_true(end > start); /* mem.c's own region table lives there */
    assert_true(mem_protected(start, 1));
    assert_true(mem_protected(end - 1, 1));
    assert_true(mem_protected(start - 1, 2));  /* straddles the start */
    assert_true(mem_protected(end - 1, 100));  /* straddles the end */
    assert_true(mem_protected(start - 8, end - start + 16)); /* covers it */
    assert_false(mem_protected(start - 1, 1));
    assert_false(mem_protected(end, 1));
    assert_false(mem_protected(start, 0));
    assert_false(mem_protected(0, start)); /* ends right at the start */
    assert_true(mem_protected(0, UINT64_MAX));
    assert_false(mem_protected(end, UINT64_MAX - end)); /* up to the top, never wrapping */
    assert_false(mem_protected(ram, TP_RAM_SIZE));
}

static void test_wrap_around_refused(void **state)
{
    (void)state;
    /* addr + len wraps to a small number that a naive end check would accept. */
    assert_false(mem_range_ok(ram + 8, UINT64_MAX - 7, FW_MEM_READABLE));
    assert_false(mem_range_ok(UINT64_MAX, 2, FW_MEM_READABLE));
    assert_false(mem_range_ok(ram + 8, UINT64_MAX, FW_MEM_READABLE));
}

static void test_region_at_top_of_address_space(void **state)
{
    (void)state;
    /* Only checked, never dereferenced: the region is fictitious. */
    tp_regions[2].start = UINTPTR_MAX - 15u;
    tp_regions[2].length = 16;
    tp_regions[2].flags = FW_MEM_READABLE;
    tp_region_count = 3;
    fw_platform_install(tp_platform());
    assert_int_equal(mem_init(), 3);
    assert_true(mem_range_ok((uint64_t)UINTPTR_MAX - 15u, 16, FW_MEM_READABLE));
    assert_true(mem_range_ok((uint64_t)UINTPTR_MAX, 1, FW_MEM_READABLE));
    assert_false(mem_range_ok((uint64_t)UINTPTR_MAX, 2, FW_MEM_READABLE));
    assert_false(mem_range_ok((uint64_t)UINTPTR_MAX - 15u, 17, FW_MEM_READABLE));
}

static void test_read_copies_and_refuses(void **state)
{
    uint8_t out[8];
    (void)state;
    memcpy(tp_ram + 10, "abcdefgh", 8);
    memset(out, 0x55, sizeof out);
    assert_int_equal(mem_read(ram + 10, out, 8), FW_OK);
    assert_memory_equal(out, "abcdefgh", 8);
    memset(out, 0x55, sizeof out);
    assert_int_equal(mem_read(ram + TP_RAM_SIZE - 4, out, 8), FW_E_OUT_OF_RANGE);
    assert_int_equal(out[0], 0x55); /* nothing copied */
    tp_rom[0] = 9;
    assert_int_equal(mem_read(rom, out, 1), FW_OK);
    assert_int_equal(out[0], 9);
}

static void test_inaccessible_bytes_inside_a_region_are_refused(void **state)
{
    uint8_t out[4] = {0x55, 0x55, 0x55, 0x55};
    uint8_t data[4] = {1, 2, 3, 4};
    uint8_t mask[1] = {0xFF};
    (void)state;
    tp_hole_start = (uintptr_t)(tp_ram + 32);
    tp_hole_length = 8;
    assert_int_equal(mem_read(ram + 28, out, 4), FW_OK);       /* just before the hole */
    assert_int_equal(mem_read(ram + 40, out, 4), FW_OK);       /* just after it */
    assert_int_equal(mem_read(ram + 30, out, 4), FW_E_OUT_OF_RANGE); /* into it */
    assert_int_equal(mem_read(ram + 36, out, 1), FW_E_OUT_OF_RANGE); /* inside it */
    assert_int_equal(mem_write(ram + 38, data, 4), FW_E_OUT_OF_RANGE);
    assert_int_equal(mem_masked_write(ram + 33, data, mask, 1, out), FW_E_OUT_OF_RANGE);
    assert_int_equal(tp_ram[38], 0); /* nothing written */
}

static void test_write_respects_read_only(void **state)
{
    (void)state;
    assert_int_equal(mem_write(ram + 3, (const uint8_t *)"xy", 2), FW_OK);
    assert_memory_equal(tp_ram + 3, "xy", 2);
    assert_int_equal(mem_write(rom + 3, (const uint8_t *)"xy", 2), FW_E_READ_ONLY);
    assert_int_equal(tp_rom[3], 0);
    /* Straddling from RAM into nothing: out of range, and no partial write. */
    assert_int_equal(mem_write(ram + TP_RAM_SIZE - 1, (const uint8_t *)"zz", 2),
                     FW_E_OUT_OF_RANGE);
    assert_int_equal(tp_ram[TP_RAM_SIZE - 1], 0);
    assert_int_equal(mem_write(ram - 10, (const uint8_t *)"zz", 2), FW_E_OUT_OF_RANGE);
    assert_int_equal(tp_mem.guard0[54], 0);
    assert_int_equal(tp_lock_depth, 0);
}

static void test_overlapping_write_is_memmove(void **state)
{
    (void)state;
    memcpy(tp_ram, "0123456789", 10);
    assert_int_equal(mem_write(ram + 2, tp_ram, 8), FW_OK);
    assert_memory_equal(tp_ram, "0101234567", 10);
    memcpy(tp_ram, "0123456789", 10);
    assert_int_equal(mem_write(ram, tp_ram + 2, 8), FW_OK);
    assert_memory_equal(tp_ram, "2345678989", 10);
}

static void test_masked_write(void **state)
{
    const uint8_t value[2] = {0xFF, 0x0A};
    const uint8_t mask[2] = {0x0F, 0x0F};
    uint8_t after[2];
    unsigned locks;
    (void)state;
    tp_ram[20] = 0xA0;
    tp_ram[21] = 0x5F;
    locks = tp_locks_taken;
    assert_int_equal(mem_masked_write(ram + 20, value, mask, 2, after), FW_OK);
    assert_int_equal(tp_ram[20], 0xAF);
    assert_int_equal(tp_ram[21], 0x5A);
    assert_memory_equal(after, tp_ram + 20, 2);
    assert_int_equal(tp_locks_taken, locks + 1); /* done under the lock */
    assert_int_equal(mem_masked_write(rom, value, mask, 2, after), FW_E_READ_ONLY);
    assert_int_equal(tp_rom[0], 0);
}

static void test_overlapping_regions_any_may_grant(void **state)
{
    (void)state;
    /* A read-only view listed first must not hide the writable region behind it. */
    tp_regions[2] = tp_regions[0];
    tp_regions[0].flags = FW_MEM_READABLE;
    tp_region_count = 3;
    fw_platform_install(tp_platform());
    mem_init();
    assert_int_equal(mem_write(ram, (const uint8_t *)"k", 1), FW_OK);
    assert_int_equal(tp_ram[0], 'k');
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_inside_and_edges, setup),
        cmocka_unit_test_setup(test_protected_section_bounds, setup),
        cmocka_unit_test_setup(test_wrap_around_refused, setup),
        cmocka_unit_test_setup(test_region_at_top_of_address_space, setup),
        cmocka_unit_test_setup(test_read_copies_and_refuses, setup),
        cmocka_unit_test_setup(test_inaccessible_bytes_inside_a_region_are_refused, setup),
        cmocka_unit_test_setup(test_write_respects_read_only, setup),
        cmocka_unit_test_setup(test_overlapping_write_is_memmove, setup),
        cmocka_unit_test_setup(test_masked_write, setup),
        cmocka_unit_test_setup(test_overlapping_regions_any_may_grant, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
