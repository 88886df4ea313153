// The dynamics algorithms in one translation unit: aba, crba, gravity and com share their instantiations.
#include "aba.cpp"
#include "aba_scaled.cpp"
#include "crba.cpp"
#include "com.cpp"
#include "gravity.cpp"
