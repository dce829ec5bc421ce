/* placeholder: being written */
typedef int skin_placeholder_image_t;
