/* placeholder: being written */
typedef int skin_placeholder_phase_t;
