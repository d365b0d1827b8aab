#include <sstream>

#include "ntraycer/core/error.h"
#include "ntraycer/io/import.h"

namespace ntraycer {

std::string format_number(double x) {
    std::ostringstream os;
    os.precision(4);
    os << x;
    return os.str();
}

std::string ImportReport::summary() const {
    std::ostringstream os;
    os << file << ": " << meshes << " meshes, " << primitives << " primitives, " << triangles
       << " triangles, " << quads << " quads, " << instances << " instances, " << cameras
       << " cameras, " << lights << " lights, " << materials.size() << " materials";
    if (!warnings.empty()) os << ", " << warnings.size() << " warnings";
    return os.str();
}

std::string ImportReport::full() const {
    std::ostringstream os;
    os << summary() << "\n";
    os << "materials:\n";
    for (const auto& m : materials) os << "  " << m << "\n";
    if (!extensions.empty()) {
        os << "extensions:\n";
        for (const auto& e : extensions) os << "  " << e << "\n";
    }
    if (!features.empty()) {
        os << "features:\n";
        for (const auto& f : features) os << "  " << f << "\n";
    }
    if (!warnings.empty()) {
        os << "warnings:\n";
        for (const auto& w : warnings) os << "  " << w << "\n";
    }
    return os.str();
}

}  // namespace ntraycer
