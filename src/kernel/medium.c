/* placeholder: being written */
typedef int skin_placeholder_medium_t;
