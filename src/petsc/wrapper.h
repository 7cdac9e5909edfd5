#include <petscksp.h>
#include <petscpkg_version.h>
