/* placeholder */ extern "C" int skin_oiio_placeholder(void) { return 0; }
