/*
 * param_cmd.h - the parameter requests of the PC protocol (PARAM_COUNT, PARAM_INFO, PARAM_GET,
 * PARAM_SET, PARAM_SAVE, PARAM_LOAD, PARAM_DEFAULTS), served from the registry of param.h.
 */
#ifndef PARAM_CMD_H
#define PARAM_CMD_H

/* Register the parameter requests with the protocol (after proto_init); 0 or -1. */
int param_cmd_init(void);

#endif /* PARAM_CMD_H */
