/* placeholder: being written */
typedef int skin_placeholder_microfacet_t;
