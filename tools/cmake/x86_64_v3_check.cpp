// Configure-time check (CMakeLists.txt, TRACKSETTLE_ARCH=auto): exits 0 where this CPU runs
// x86-64-v3 code (AVX, AVX2, BMI1/2, F16C, FMA, LZCNT, MOVBE, XSAVE), so the offline code may be
// built for it.
int main() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("x86-64-v3") ? 0 : 1;
}
