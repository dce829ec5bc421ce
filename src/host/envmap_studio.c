/*
 * envmap_studio.c — a procedural soft studio environment (see envmap.h for the layout).
 *
 * The radiance of a texel is the value at its centre's direction d (light.h mapping, no
 * rotation): a dim sky dome over a dim warm floor, blended across the horizon, plus three
 * soft discs (key, fill, rim). A disc of colour c, strength s, radius a and soft edge b
 * adds c s smoothstep(cos b, cos a, dot(d, centre)): full inside a, zero beyond b.
 * Values are linear radiance in arbitrary units (the scene's scale sets the exposure);
 * the key dominates, fill and sky keep the shadows open, the floor is dark.
 */
#include <math.h>
#include <string.h>

#include "skin/envmap.h"

#define SKIN_STUDIO_PI 3.14159265358979323846

typedef struct skin_studio_disc {
    double color[3];     /* linear RGB, relative */
    double strength;     /* multiplies color */
    double radius_deg;   /* full strength inside */
    double edge_deg;     /* zero beyond */
    double elevation_deg; /* above the horizon */
    double azimuth_deg;  /* from +z, positive towards +x */
} skin_studio_disc_t;

static const skin_studio_disc_t skin_studio_discs[3] = {
    {{1.00, 0.88, 0.72}, 12.0, 18.0, 26.0, 35.0, -40.0}, /* key: camera left, above */
    {{0.70, 0.80, 1.00}, 2.5, 30.0, 45.0, 10.0, 55.0},   /* fill: camera right, low */
    {{1.00, 1.00, 1.00}, 6.0, 8.0, 14.0, 25.0, 180.0},   /* rim: behind the subject */
};

static double skin_studio_smoothstep(double e0, double e1, double x)
{
    double t = (x - e0) / (e1 - e0);
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    return t * t * (3.0 - 2.0 * t);
}

/* World direction at elevation `el` above the horizon and azimuth `az` from +z to +x. */
static void skin_studio_direction(double el_deg, double az_deg, double d[3])
{
    double el = el_deg * SKIN_STUDIO_PI / 180.0, az = az_deg * SKIN_STUDIO_PI / 180.0;
    d[0] = cos(el) * sin(az);
    d[1] = sin(el);
    d[2] = cos(el) * cos(az);
}

static void skin_studio_radiance(const double d[3], float out[3])
{
    const double ground[3] = {0.045, 0.040, 0.035};
    double sky = 0.06 + 0.06 * (d[1] > 0.0 ? d[1] : 0.0);
    double horizon = sin(3.0 * SKIN_STUDIO_PI / 180.0);
    double t = skin_studio_smoothstep(-horizon, horizon, d[1]);
    double rgb[3];
    for (int k = 0; k < 3; k++)
        rgb[k] = (1.0 - t) * ground[k] + t * sky;
    for (int i = 0; i < 3; i++) {
        const skin_studio_disc_t *disc = &skin_studio_discs[i];
        double c[3];
        skin_studio_direction(disc->elevation_deg, disc->azimuth_deg, c);
        double cos_angle = d[0] * c[0] + d[1] * c[1] + d[2] * c[2];
        double inside = skin_studio_smoothstep(cos(disc->edge_deg * SKIN_STUDIO_PI / 180.0),
                                               cos(disc->radius_deg * SKIN_STUDIO_PI / 180.0), cos_angle);
        for (int k = 0; k < 3; k++)
            rgb[k] += disc->color[k] * disc->strength * inside;
    }
    for (int k = 0; k < 3; k++)
        out[k] = (float)rgb[k];
}

skin_result_t skin_envmap_make_studio(skin_context_t *ctx, int width, int height, skin_image_t *img)
{
    memset(img, 0, sizeof *img);
    skin_result_t rc = skin_image_create(ctx, img, width, height, 3, NULL);
    if (rc != SKIN_OK)
        return rc;
    for (int y = 0; y < height; y++) {
        double theta = SKIN_STUDIO_PI * (y + 0.5) / height;
        for (int x = 0; x < width; x++) {
            double phi = 2.0 * SKIN_STUDIO_PI * ((x + 0.5) / width - 0.5);
            double d[3] = {sin(theta) * sin(phi), cos(theta), -sin(theta) * cos(phi)};
            skin_studio_radiance(d, skin_image_pixel(img, x, y));
        }
    }
    return SKIN_OK;
}
