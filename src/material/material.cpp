#include "ntraycer/material/material.h"

namespace ntraycer {

std::vector<std::string> material_type_names() {
    return []<size_t... I>(std::index_sequence<I...>) {
        return std::vector<std::string>{
            std::string(std::variant_alternative_t<I, Material>::kName)...};
    }
    (std::make_index_sequence<std::variant_size_v<Material>>{});
}

}  // namespace ntraycer
