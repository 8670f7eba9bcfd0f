/*
 * fw_config.h - the single configuration header of the agent and the firmware core.
 *
 * Every size and period the core depends on is defined here, once, so that a platform can
 * override it from its build (-DFW_MAX_PAYLOAD=256 for a small MCU, say) without touching the
 * core. All buffers in the core are fixed-size arrays dimensioned from these values; nothing is
 * allocated at run time.
 */
#ifndef FW_CONFIG_H
#define FW_CONFIG_H

/* Control-cycle period: the thesis firmware ran its control loop every 10 ms. */
#ifndef FW_CYCLE_PERIOD_US
#define FW_CYCLE_PERIOD_US 10000u
#endif

/* Largest DATA a frame may carry in either direction (the protocol requires at least 128). */
#ifndef FW_MAX_PAYLOAD
#define FW_MAX_PAYLOAD 1024u
#endif

/* How many parameters the registry can hold: the joint model alone registers six per joint
 * (126), the motion and balance modules about 60 more. */
#ifndef FW_PARAM_MAX
#define FW_PARAM_MAX 256u
#endif

/* How many memory regions the platform may report. */
#ifndef FW_MEM_REGIONS_MAX
#define FW_MEM_REGIONS_MAX 16u
#endif

/* Longest region name, including the terminating NUL. */
#define FW_MEM_REGION_NAME_MAX 12u

/* Longest log message text after formatting; longer messages are truncated, not dropped. */
#ifndef FW_LOG_TEXT_MAX
#define FW_LOG_TEXT_MAX 200u
#endif

/* Functions the control cycle calls, in registration order (motion, balance, ... later). */
#ifndef FW_CYCLE_HOOKS_MAX
#define FW_CYCLE_HOOKS_MAX 16u
#endif

/* Command tables the protocol's dispatcher walks (memory, parameters, log, status, streaming,
 * the motion commands: one per module). */
#ifndef FW_PROTO_TABLES_MAX
#define FW_PROTO_TABLES_MAX 8u
#endif

/* Longest build-id accepted from the platform (GNU build-ids are 20 bytes with sha1). */
#define FW_BUILD_ID_MAX 32u

/* Status messages: default period, and the largest period accepted (keeps rounding in u16). */
#define FW_STATUS_PERIOD_DEFAULT_MS 500u
#define FW_STATUS_PERIOD_MAX_MS 60000u

/* Target-side streaming (stream.h): streams, address ranges per stream. */
#ifndef FW_STREAM_MAX
#define FW_STREAM_MAX 4u
#endif
#ifndef FW_STREAM_RANGES_MAX
#define FW_STREAM_RANGES_MAX 32u
#endif

/*
 * The PC link's capacity in bytes per second (1 Mbaud, 10 bits per byte with 8N1) and the share
 * of it that streams may claim: the rest stays free for replies, log and status, so a full
 * stream configuration never starves the requests that reconfigure it.
 */
#ifndef FW_LINK_BYTES_PER_S
#define FW_LINK_BYTES_PER_S 100000u
#endif
#ifndef FW_STREAM_LINK_PERCENT
#define FW_STREAM_LINK_PERCENT 80u
#endif

#endif /* FW_CONFIG_H */
