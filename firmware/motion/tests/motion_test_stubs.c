/*
 * motion_test_stubs.c - the stand-in for the robot adapter (motion_io.c) in the unit tests:
 * the tests write motion_in themselves and read motion_out, no robot layer involved.
 */
#include "motion_io.h"

motion_input_t motion_in;
motion_output_t motion_out;
unsigned motion_test_gyro_calibrations;

void motion_io_read(void)
{
}

void motion_io_write(void)
{
}

void motion_io_calibrate_gyros(void)
{
    motion_test_gyro_calibrations++;
}
