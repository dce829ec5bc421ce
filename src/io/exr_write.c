/* placeholder: being written */
typedef int skin_placeholder_exr_write_t;
