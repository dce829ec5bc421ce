/*
 * film_internal.h — what the three files of the film module share (film.c, film_file.c,
 * film_merge.c) and nobody else: the EXR channel layout, the header attributes a render
 * file must carry, and seed lists.
 *
 * A seed list is the text of the `seed` attribute: one or more decimal 64-bit integers
 * separated by commas, no spaces, no sign, no repeats ("42", "1,2,3").
 */
#ifndef SKIN_FILM_INTERNAL_H
#define SKIN_FILM_INTERNAL_H

#include <stdint.h>

#include "skin/film.h"
#include "skin/image.h"

/* Channels of a film EXR: 16 AOV values, and samples.count when counts differ. */
#define SKIN_FILM_AOV_CHANNELS 16
#define SKIN_FILM_FILE_CHANNELS_MAX (SKIN_FILM_AOV_CHANNELS + 1)
#define SKIN_FILM_SAMPLES_CHANNEL "samples.count"

/* Channel names in the order the film fills them (beauty, subsurface, specular, variance,
 * normal, depth). */
extern const char *const skin_film_channel_names[SKIN_FILM_AOV_CHANNELS];

/* Non-zero for a key the film writes itself or the EXR format reserves. */
int skin_film_key_reserved(const char *key);

/* What a render file's header says about its geometry (the pixels follow it). */
typedef struct skin_film_header {
    int full_width, full_height; /* the frame */
    skin_film_crop_t crop;       /* the part the file holds; its pixel size */
    int spp;                     /* samples per pixel (smallest count when they differ) */
} skin_film_header_t;

/*
 * Check the attributes of a render file (read from `path`, which names it in messages):
 * every film attribute present with its type, a frame within the image limits, a crop
 * inside it, spp >= 0, a valid seed list. Fills *header and, when meta is not NULL, *meta.
 * Errors: SKIN_ERR_BAD_INPUT "<path>: ...".
 */
skin_result_t skin_film_header_parse(skin_context_t *ctx, const char *path, const skin_image_t *attributes,
                                     skin_film_header_t *header, skin_film_meta_t *meta);

/*
 * Parse a seed list into seeds[0 .. *count) (at most `max`). Returns 1 on success, 0 when
 * the text is empty, malformed, overflows 64 bits, repeats a seed or holds more than
 * `max`. `seeds` may be NULL to only count and check the syntax (repeats are then not
 * detected; `max` still bounds the count).
 */
int skin_film_seed_list_parse(const char *text, uint64_t *seeds, int max, int *count);

#endif
