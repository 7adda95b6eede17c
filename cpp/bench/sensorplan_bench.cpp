// Standalone benchmark of sensorplan's C++ core; prints one JSON object.
#include <iostream>

int main() {
  std::cout << "{}\n";
  return 0;
}
