// Explicit instantiations of every controller of the registry (FLEXCTL_CONTROLLERS) for float and double,
// compiled with the strict embedded flags (cpp/tests/CMakeLists.txt) so that every member function is checked.
// Each controller's list, FLEXCTL_STRICT_<stem>(S), stands at the top of its test_<stem>.cpp; the generated
// strict_lists.hpp includes every test_*.cpp that defines one, with FLEXCTL_STRICT_ONLY defined (each such file
// then reads as its list only). A row of the registry without its list does not compile.
#include "flexctl/flexctl.hpp"

#define FLEXCTL_STRICT_ONLY 1
#include "strict_lists.hpp"

#define FLEXCTL_STRICT_ROW(stem, Class) FLEXCTL_STRICT_##stem(float) FLEXCTL_STRICT_##stem(double)
FLEXCTL_CONTROLLERS(FLEXCTL_STRICT_ROW)
