#include "ntraycer/core/error.h"

#include <string>

namespace ntraycer {

void check_failed(const char* expr, const char* file, int line) {
    throw InternalError(std::string("internal check failed: ") + expr + " at " + file + ":" +
                        std::to_string(line) + " (this is a bug in ntraycer; please report it)");
}

}  // namespace ntraycer
