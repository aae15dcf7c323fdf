/* lense.h: the C ABI of lense-core (core/ffi/src/lib.rs is the implementation and its
 * documentation). An agent of the paper's handcrafted-only ensemble (ESF, GOOD, VFH, k = 3,
 * Motyka distance) lives in memory the caller provides; every function returns LENSE_OK or
 * a negative error code, never aborts, never allocates. Views are arrays of x, y, z floats
 * (metres, sensor frame, sensor at the origin). Saved images are the core's format: what
 * `lense memory export` writes and the Rust firmware example saves and loads. */
#ifndef LENSE_H
#define LENSE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define LENSE_MAX_POINTS 1500 /* most points of a view */
#define LENSE_CAPACITY 16     /* instances per member */
#define LENSE_CATEGORIES 8    /* categories */
#define LENSE_NAME_BYTES 16   /* bytes of a category name */

#define LENSE_OK 0
#define LENSE_E_ARGUMENT (-1) /* a null pointer or a length that does not describe the data */
#define LENSE_E_BUFFER (-2)   /* a caller buffer too small */
#define LENSE_E_CAPACITY (-3) /* a view over LENSE_MAX_POINTS, a memory or category table full */
#define LENSE_E_IMAGE (-4)    /* a saved image that is not one, corrupted, or not this agent's */
#define LENSE_E_VIEW (-5)     /* a view that cannot be described (empty, non-finite, ...) */
#define LENSE_E_NAME (-6)     /* a category name empty, too long, not UTF-8 or in use */
#define LENSE_E_OTHER (-7)    /* any other error of the core */

typedef struct LenseAgent lense_agent;

/* Bytes of memory lense_agent_init needs (alignment padding included). */
size_t lense_agent_size(void);

/* Creates an agent in `memory` (`len` bytes), which the caller keeps, unmoved and otherwise
 * unused, for as long as it uses *out. */
int32_t lense_agent_init(uint8_t *memory, size_t len, lense_agent **out);

/* Teaches the view `xyz` (`n` points) as an instance of the category `label`. */
int32_t lense_teach(lense_agent *agent, const char *label, const float *xyz, size_t n);

/* Recognises the view `xyz`: the category's name (NUL-terminated; "unknown" when nothing is
 * known) into `label` (`label_len` bytes), the winner's votes into `*votes` (may be NULL). */
int32_t lense_recognize(lense_agent *agent, const float *xyz, size_t n, char *label,
                        size_t label_len, uint32_t *votes);

/* Saves the agent into `buf` (`len` bytes); its length into `*written`. */
int32_t lense_save(lense_agent *agent, uint8_t *buf, size_t len, size_t *written);

/* Replaces the agent's state by the image `buf` (`len` bytes); unchanged on error. */
int32_t lense_load(lense_agent *agent, const uint8_t *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* LENSE_H */
