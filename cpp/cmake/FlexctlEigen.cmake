# Find Eigen >= 3.4: a system install, or the one cmeel-eigen puts under
# <site-packages>/cmeel.prefix (its config is in share/eigen3/cmake).
if(TARGET Eigen3::Eigen)
  return()
endif()
set(_flexctl_eigen_hints "")
foreach(_p IN LISTS CMAKE_PREFIX_PATH)
  list(APPEND _flexctl_eigen_hints "${_p}/cmeel.prefix")
endforeach()
# The Python that drives the build (pip, pytest) may know site-packages that
# CMAKE_PREFIX_PATH does not; ask it, but never require it.
if(NOT CMAKE_CROSSCOMPILING)
  find_program(_flexctl_python NAMES python3 python)
  if(Python_EXECUTABLE)
    set(_flexctl_python "${Python_EXECUTABLE}")
  endif()
  if(_flexctl_python)
    execute_process(
      COMMAND "${_flexctl_python}" -c "import sys,os;print(';'.join(os.path.join(p,'cmeel.prefix') for p in sys.path if p and os.path.isdir(os.path.join(p,'cmeel.prefix'))))"
      OUTPUT_VARIABLE _flexctl_py_hints OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    list(APPEND _flexctl_eigen_hints ${_flexctl_py_hints})
  endif()
endif()
find_package(Eigen3 3.4 REQUIRED NO_MODULE HINTS ${_flexctl_eigen_hints})
