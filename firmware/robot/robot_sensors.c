/*
 * robot_sensors.c - the torso's three gyros and three accelerometers.
 *
 * Every ADC sample of every channel goes through the fixed-point low-pass filter (lpf) at the
 * ADC rate, inside the ADC interrupt, as in the thesis firmware; the control cycle then takes
 * the filtered counts and converts them: gyro rate = (counts - bias) / scale, acceleration =
 * (counts - zero-g level) / scale. The nominal figures are those of the simulated parts
 * (5 mV per deg/s and 300 mV per g around 1.65 V on a 3.3 V 10-bit ADC); all are parameters.
 *
 * The gyros' zero-rate levels differ part to part and drift, so the bias is measured: the
 * mean filtered count over robot.gyro_calib_cycles cycles while the robot is still, at start
 * and whenever the PC sets fw_flags.calibrating (cleared when done). Until the first
 * calibration ends the nominal mid-scale level is used.
 */
#include "robot_sensors.h"

#include "fw_main.h"
#include "lpf.h"
#include "param.h"
#include "robot.h"

float robot_gyro_rad_s[3];
float robot_accel_g[3];
uint16_t robot_adc_raw[ROBOT_ADC_CHANNELS];
uint16_t robot_adc_filtered[ROBOT_ADC_CHANNELS];
float robot_gyro_bias_counts[3];
uint32_t robot_adc_samples;

static lpf_t filters[ROBOT_ADC_CHANNELS];
static uint8_t lpf_p_q6;
static float gyro_counts_per_rad_s;
static float accel_counts_per_g;
static float accel_zero_counts;
static float gyro_zero_counts;
static uint16_t calib_cycles;
static uint16_t calib_done_cycles;
static uint32_t calib_sum[3];
static uint8_t calibrating;

static const param_def_t sensor_params[] = {
    PARAM_U8("robot.adc_lpf_p", lpf_p_q6, 0, 63, 56, PARAM_FLAG_PERSISTENT, "1/64",
             "Low-pass smoothing p of every ADC channel at the ADC rate (out = in(1-p) + out p)"),
    PARAM_F32("robot.gyro_counts_per_rad_s", gyro_counts_per_rad_s, 1.0f, 1000.0f, 88.92f,
              PARAM_FLAG_PERSISTENT, "counts/(rad/s)", "Gyro scale factor"),
    PARAM_F32("robot.gyro_zero_counts", gyro_zero_counts, 0.0f, 1023.0f, 512.0f,
              PARAM_FLAG_PERSISTENT, "counts",
              "Nominal zero-rate level, used until a calibration has run"),
    PARAM_F32("robot.accel_counts_per_g", accel_counts_per_g, 1.0f, 1000.0f, 93.09f,
              PARAM_FLAG_PERSISTENT, "counts/g", "Accelerometer scale factor"),
    PARAM_F32("robot.accel_zero_counts", accel_zero_counts, 0.0f, 1023.0f, 512.0f,
              PARAM_FLAG_PERSISTENT, "counts", "Accelerometer zero-g level"),
    PARAM_U16("robot.gyro_calib_cycles", calib_cycles, 1, 3000, 50, PARAM_FLAG_PERSISTENT,
              "cycles", "Length of a gyro bias calibration"),
};

void robot_sensors_register_params(void)
{
    (void)PARAM_REGISTER_TABLE(sensor_params);
}

void robot_sensors_init(void)
{
    unsigned i;
    robot_adc_samples = 0;
    for (i = 0; i < ROBOT_ADC_CHANNELS; i++) {
        /* Start at mid-scale, where a still, upright IMU reads (except accel z). */
        lpf_init(&filters[i], lpf_p_q6, 512u);
        robot_adc_raw[i] = 512u;
        robot_adc_filtered[i] = 512u;
    }
    for (i = 0; i < 3u; i++) {
        robot_gyro_rad_s[i] = 0.0f;
        robot_accel_g[i] = 0.0f;
        robot_gyro_bias_counts[i] = gyro_zero_counts;
    }
    robot_sensors_start_calibration();
}

void robot_sensors_start_calibration(void)
{
    unsigned i;
    for (i = 0; i < 3u; i++) {
        calib_sum[i] = 0;
    }
    calib_done_cycles = 0;
    calibrating = 1;
    fw_flags.calibrating = 1;
}

void robot_sensors_sample(void)
{
    unsigned i;
    if (fw_platform() == NULL || fw_devices() == NULL) {
        return;
    }
    for (i = 0; i < ROBOT_ADC_CHANNELS; i++) {
        uint16_t raw = fw_devices()->adc_read(i);
        robot_adc_raw[i] = raw;
        robot_adc_filtered[i] = lpf_step(&filters[i], raw);
    }
    robot_adc_samples++;
}

static void calibration_step(const uint16_t *counts)
{
    unsigned i;
    if (!calibrating) {
        if (!fw_flags.calibrating) {
            return;
        }
        robot_sensors_start_calibration(); /* the PC asked for one */
    }
    for (i = 0; i < 3u; i++) {
        calib_sum[i] += counts[ROBOT_ADC_GYRO_X + i];
    }
    if (++calib_done_cycles < calib_cycles) {
        return;
    }
    for (i = 0; i < 3u; i++) {
        robot_gyro_bias_counts[i] = (float)calib_sum[i] / (float)calib_done_cycles;
    }
    calibrating = 0;
    fw_flags.calibrating = 0;
}

void robot_sensors_update(void)
{
    uint16_t counts[ROBOT_ADC_CHANNELS];
    unsigned i;
    if (fw_platform() == NULL || fw_devices() == NULL) {
        return;
    }
    fw_platform()->irq_lock(); /* a consistent set: the ADC interrupt writes these */
    for (i = 0; i < ROBOT_ADC_CHANNELS; i++) {
        lpf_set_p(&filters[i], lpf_p_q6);
        counts[i] = robot_adc_filtered[i];
    }
    fw_platform()->irq_unlock();
    calibration_step(counts);
    for (i = 0; i < 3u; i++) {
        robot_gyro_rad_s[i] =
            ((float)counts[ROBOT_ADC_GYRO_X + i] - robot_gyro_bias_counts[i]) /
            gyro_counts_per_rad_s;
        robot_accel_g[i] =
            ((float)counts[ROBOT_ADC_ACCEL_X + i] - accel_zero_counts) / accel_counts_per_g;
    }
}
