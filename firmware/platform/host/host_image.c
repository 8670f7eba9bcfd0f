/*
 * host_image.c - build-id and memory regions via dl_iterate_phdr (see host_image.h).
 */
#define _GNU_SOURCE
#include "host_image.h"

#include <elf.h>
#include <link.h>
#include <string.h>

#include "fw_main.h"

#if defined(__SANITIZE_ADDRESS__)
#define HOST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HOST_ASAN 1
#endif
#endif
#ifdef HOST_ASAN
#include <sanitizer/asan_interface.h>
#endif

typedef struct {
    uintptr_t anchor;
    const struct dl_phdr_info *found; /* valid only inside the callback */
    int (*visit)(const struct dl_phdr_info *info, void *arg);
    void *arg;
    int result;
} image_search_t;

static int contains_anchor(const struct dl_phdr_info *info, uintptr_t anchor)
{
    ElfW(Half) i;
    for (i = 0; i < info->dlpi_phnum; i++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        uintptr_t start = (uintptr_t)info->dlpi_addr + (uintptr_t)ph->p_vaddr;
        if (ph->p_type == PT_LOAD && anchor >= start && anchor - start < ph->p_memsz) {
            return 1;
        }
    }
    return 0;
}

static int search_cb(struct dl_phdr_info *info, size_t size, void *data)
{
    image_search_t *s = data;
    (void)size;
    if (!contains_anchor(info, s->anchor)) {
        return 0;
    }
    s->result = s->visit(info, s->arg);
    return 1; /* stop iterating */
}

/* Run visit on the object holding anchor; returns visit's result, or 0 if none holds it. */
static int with_image(const void *anchor, int (*visit)(const struct dl_phdr_info *, void *),
                      void *arg)
{
    image_search_t s;
    s.anchor = (uintptr_t)anchor;
    s.found = NULL;
    s.visit = visit;
    s.arg = arg;
    s.result = 0;
    dl_iterate_phdr(search_cb, &s);
    return s.result;
}

typedef struct {
    uint8_t *out;
    size_t max;
} build_id_req_t;

static size_t align4(size_t n)
{
    return (n + 3u) & ~(size_t)3u;
}

static int build_id_visit(const struct dl_phdr_info *info, void *arg)
{
    build_id_req_t *req = arg;
    ElfW(Half) i;
    for (i = 0; i < info->dlpi_phnum; i++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        const uint8_t *p;
        size_t left;
        if (ph->p_type != PT_NOTE) {
            continue;
        }
        p = (const uint8_t *)(info->dlpi_addr + ph->p_vaddr);
        left = ph->p_memsz;
        while (left >= sizeof(ElfW(Nhdr))) {
            ElfW(Nhdr) nh;
            size_t name_size, desc_size, total;
            memcpy(&nh, p, sizeof nh);
            name_size = align4(nh.n_namesz);
            desc_size = align4(nh.n_descsz);
            total = sizeof nh + name_size + desc_size;
            if (total > left) {
                break; /* malformed note: stop rather than read past the segment */
            }
            if (nh.n_type == NT_GNU_BUILD_ID && nh.n_namesz == 4 &&
                memcmp(p + sizeof nh, "GNU", 4) == 0) {
                if (nh.n_descsz > req->max) {
                    return 0;
                }
                memcpy(req->out, p + sizeof nh + name_size, nh.n_descsz);
                return (int)nh.n_descsz;
            }
            p += total;
            left -= total;
        }
    }
    return 0;
}

size_t host_image_build_id(const void *anchor, uint8_t *out, size_t max)
{
    build_id_req_t req;
    req.out = out;
    req.max = max;
    return (size_t)with_image(anchor, build_id_visit, &req);
}

typedef struct {
    fw_mem_region_t *out;
    size_t max;
    size_t n;
} regions_req_t;

static void add_region(regions_req_t *req, uintptr_t start, uintptr_t end, uint8_t flags,
                       const char *name)
{
    fw_mem_region_t *r;
    if (end <= start || req->n >= req->max) {
        return;
    }
    r = &req->out[req->n++];
    r->start = start;
    r->length = end - start;
    r->flags = flags;
    strncpy(r->name, name, sizeof r->name - 1u);
    r->name[sizeof r->name - 1u] = '\0';
}

static int regions_visit(const struct dl_phdr_info *info, void *arg)
{
    regions_req_t *req = arg;
    uintptr_t relro_start = 0, relro_end = 0;
    ElfW(Half) i;

    for (i = 0; i < info->dlpi_phnum; i++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        if (ph->p_type == PT_GNU_RELRO) {
            relro_start = (uintptr_t)info->dlpi_addr + (uintptr_t)ph->p_vaddr;
            relro_end = relro_start + (uintptr_t)ph->p_memsz;
        }
    }
    for (i = 0; i < info->dlpi_phnum; i++) {
        const ElfW(Phdr) *ph = &info->dlpi_phdr[i];
        uintptr_t start, end;
        if (ph->p_type != PT_LOAD || !(ph->p_flags & PF_R)) {
            continue;
        }
        start = (uintptr_t)info->dlpi_addr + (uintptr_t)ph->p_vaddr;
        end = start + (uintptr_t)ph->p_memsz;
        if (!(ph->p_flags & PF_W)) {
            add_region(req, start, end, FW_MEM_READABLE,
                       (ph->p_flags & PF_X) ? "text" : "rodata");
        } else if (relro_end > start && relro_start < end) {
            /* Split around the relro range: writable, read-only, writable. */
            uintptr_t ro_start = relro_start > start ? relro_start : start;
            uintptr_t ro_end = relro_end < end ? relro_end : end;
            add_region(req, start, ro_start, FW_MEM_READABLE | FW_MEM_WRITABLE, "data");
            add_region(req, ro_start, ro_end, FW_MEM_READABLE, "relro");
            add_region(req, ro_end, end, FW_MEM_READABLE | FW_MEM_WRITABLE, "data");
        } else {
            add_region(req, start, end, FW_MEM_READABLE | FW_MEM_WRITABLE, "data");
        }
    }
    return (int)req->n;
}

size_t host_image_regions(const void *anchor, fw_mem_region_t *out, size_t max)
{
    regions_req_t req;
    req.out = out;
    req.max = max;
    req.n = 0;
    return (size_t)with_image(anchor, regions_visit, &req);
}

size_t host_image_firmware_build_id(uint8_t *out, size_t max)
{
    return host_image_build_id(&fw_identity, out, max);
}

size_t host_image_firmware_regions(fw_mem_region_t *out, size_t max)
{
    return host_image_regions(&fw_identity, out, max);
}

void host_irq_lock(void)
{
}

void host_irq_unlock(void)
{
}

int host_mem_accessible(uintptr_t addr, size_t len)
{
#ifdef HOST_ASAN
    return __asan_region_is_poisoned((void *)addr, len) == 0;
#else
    (void)addr;
    (void)len;
    return 1;
#endif
}
