/*
 * fw_identity.h - the image's identity, the one symbol the protocol's handshake needs from the
 * firmware that embeds it.
 *
 * HELLO sends its name and version and its address (the load-bias anchor the PC compares
 * with the ELF's). A firmware names itself with one line in any of its files,
 *     FW_IDENTITY("my-robot", "1.2.0");
 * and one that does not gets the agent's default {"firmware", "0"} (a weak definition in
 * proto.c, GNU toolchains; with another compiler the line is required).
 */
#ifndef FW_IDENTITY_H
#define FW_IDENTITY_H

/*
 * Exported from a shared library even when everything else is hidden, so the anchor is an
 * ordinary global symbol (in .dynsym too) wherever the workbench or a script looks it up.
 */
#if defined(__GNUC__)
#define FW_ANCHOR_VISIBLE __attribute__((visibility("default")))
#else
#define FW_ANCHOR_VISIBLE
#endif

typedef struct {
    char name[16];
    char version[12];
} fw_identity_t;

extern FW_ANCHOR_VISIBLE const fw_identity_t fw_identity;

/* Define the image's identity: name up to 15 characters, version up to 11. */
#define FW_IDENTITY(name, version) \
    FW_ANCHOR_VISIBLE const fw_identity_t fw_identity = {name, version}

#endif /* FW_IDENTITY_H */
