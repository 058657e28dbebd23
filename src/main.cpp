// tiledem command line.
#include <cstdio>

int main() {
  std::puts("tiledem 0.1.0");
  return 0;
}
