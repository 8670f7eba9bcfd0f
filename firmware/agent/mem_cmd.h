/*
 * mem_cmd.h - the memory requests of the PC protocol (READ_MEM, WRITE_MEM, READ_MANY,
 * MASKED_WRITE, MEM_REGIONS), served from the region table of mem.h.
 */
#ifndef MEM_CMD_H
#define MEM_CMD_H

/* Register the memory requests with the protocol (after proto_init); 0 or -1. */
int mem_cmd_init(void);

#endif /* MEM_CMD_H */
