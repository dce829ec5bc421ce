#include "harness.h"
int main(void) { return skin_test_finish(); }
