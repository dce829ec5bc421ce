/* placeholder: being written */
typedef int skin_placeholder_tracking_t;
