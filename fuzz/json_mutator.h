#pragma once
// A structure-aware libFuzzer mutator for JSON inputs (scene files, glTF). Byte flips rarely get
// past a JSON parser, so most mutations parse the input and change its structure instead: a
// value becomes a hostile one (huge, tiny, negative, of another type), a key the format knows is
// added with such a value, a key is written twice, a value is buried under hundreds of levels of
// nesting, an array element is repeated, an index is moved to its neighbours or far away, and a
// glTF node graph gains shared children or a cycle. One mutation in four is libFuzzer's own byte
// mutation, so inputs that do not parse still evolve.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

namespace nt_fuzz {

/// What the mutator knows of the format: its keys and its string values (enums).
struct Vocabulary {
    std::vector<std::string> keys;
    std::vector<std::string> strings;
};

/// Keys and enum/const strings of a JSON schema, collected from every "properties" object and
/// every "enum" / "const" value (so the vocabulary follows the schema without a hand-kept list).
inline void collect_schema(const nlohmann::json& s, Vocabulary& v) {
    if (s.is_object()) {
        for (auto it = s.begin(); it != s.end(); ++it) {
            if (it.key() == "properties" && it->is_object())
                for (auto p = it->begin(); p != it->end(); ++p) v.keys.push_back(p.key());
            if (it.key() == "enum" && it->is_array())
                for (const auto& e : *it)
                    if (e.is_string()) v.strings.push_back(e.get<std::string>());
            if (it.key() == "const" && it->is_string()) v.strings.push_back(it->get<std::string>());
            collect_schema(*it, v);
        }
    } else if (s.is_array()) {
        for (const auto& e : s) collect_schema(e, v);
    }
}

namespace detail {

using Rng = std::mt19937_64;

inline size_t pick(Rng& r, size_t n) { return n ? size_t(r() % n) : 0; }

/// Deepest bracket nesting of a text (strings skipped): the mutator leaves inputs deeper than
/// its own recursion should go to the byte mutator.
inline int text_depth(const uint8_t* d, size_t n) {
    int depth = 0, deepest = 0;
    bool in_string = false;
    for (size_t i = 0; i < n; ++i) {
        const char c = char(d[i]);
        if (in_string) {
            if (c == '\\')
                ++i;
            else if (c == '"')
                in_string = false;
        } else if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            deepest = std::max(deepest, ++depth);
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
    return deepest;
}

/// A value a careless or hostile writer could put anywhere.
inline nlohmann::json hostile_value(Rng& r, const Vocabulary& v) {
    switch (pick(r, 16)) {
        case 0:
            return 1e308;
        case 1:
            return -1e308;
        case 2:
            return -0.0;
        case 3:
            return 1e-45;
        case 4:
            return 4294967296.0;
        case 5:
            return std::uint64_t(18446744073709551615ull);
        case 6:
            return -1;
        case 7:
            return std::int64_t(2147483648ll);
        case 8:
            return 0;
        case 9:
            return "";
        case 10:
            return std::string(size_t(1) << (6 + pick(r, 8)), 'x');
        case 11:
            return nlohmann::json::array();
        case 12:
            return nlohmann::json::object();
        case 13:
            return nullptr;
        case 14:
            return v.strings.empty() ? nlohmann::json(true)
                                     : nlohmann::json(v.strings[pick(r, v.strings.size())]);
        default:
            return nlohmann::json(std::int64_t(pick(r, 8)));  // a small index
    }
}

/// Every value of the document, by pointer, with its parent container (null for the root).
struct Slot {
    nlohmann::json* value;
    nlohmann::json* parent;
};

inline void collect(nlohmann::json& j, nlohmann::json* parent, std::vector<Slot>& out) {
    out.push_back({&j, parent});
    if (j.is_object() || j.is_array())
        for (auto& e : j) collect(e, &j, out);
}

/// Serialises like dump(), but writes the first key of `twice` two times, the second time with
/// `second` as its value (nlohmann::json cannot hold duplicate keys).
inline void write(const nlohmann::json& j, const nlohmann::json* twice,
                  const nlohmann::json& second, std::string& out) {
    if (j.is_object()) {
        out += '{';
        bool first = true;
        for (auto it = j.begin(); it != j.end(); ++it) {
            if (!first) out += ',';
            first = false;
            out += nlohmann::json(it.key()).dump() + ':';
            write(*it, twice, second, out);
            if (&j == twice && it == j.begin()) {
                out += ',' + nlohmann::json(it.key()).dump() + ':';
                write(second, nullptr, second, out);
            }
        }
        out += '}';
    } else if (j.is_array()) {
        out += '[';
        for (size_t i = 0; i < j.size(); ++i) {
            if (i) out += ',';
            write(j[i], twice, second, out);
        }
        out += ']';
    } else {
        out += j.dump();
    }
}

/// Shared children and cycles in a glTF node graph: node a gets node b (and maybe itself, or
/// its own parent) as children.
inline bool mutate_node_graph(nlohmann::json& doc, Rng& r) {
    if (!doc.is_object() || !doc.contains("nodes") || !doc["nodes"].is_array()) return false;
    auto& nodes = doc["nodes"];
    if (nodes.empty()) return false;
    const size_t n = nodes.size();
    auto& a = nodes[pick(r, n)];
    if (!a.is_object()) return false;
    nlohmann::json kids = nlohmann::json::array();
    const size_t k = 1 + pick(r, 4);
    for (size_t i = 0; i < k; ++i) kids.push_back(std::int64_t(pick(r, n + 1)));  // n: out of range
    a["children"] = kids;
    if (pick(r, 2) && !nodes[0].is_null() && nodes[0].is_object())
        nodes[0]["mesh"] = std::int64_t(pick(r, 3));
    return true;
}

}  // namespace detail

/// One structural mutation of `data` in place (libFuzzer's custom mutator contract): returns the
/// new size, at most `max_size`.
inline size_t mutate_json(uint8_t* data, size_t size, size_t max_size, unsigned seed,
                          const Vocabulary& vocab, bool gltf) {
    using namespace detail;
    Rng r(seed);
    if (pick(r, 4) == 0 || detail::text_depth(data, size) > 400)
        return LLVMFuzzerMutate(data, size, max_size);
    nlohmann::json doc = nlohmann::json::parse(data, data + size, nullptr, false);
    if (doc.is_discarded()) return LLVMFuzzerMutate(data, size, max_size);
    std::vector<Slot> slots;
    collect(doc, nullptr, slots);
    Slot s = slots[pick(r, slots.size())];
    const nlohmann::json* twice = nullptr;
    nlohmann::json second;
    switch (pick(r, gltf ? 8 : 7)) {
        case 0:  // a hostile value in place of any value
            *s.value = hostile_value(r, vocab);
            break;
        case 1: {  // a known key with a hostile value, in some object
            nlohmann::json* obj = nullptr;
            for (int tries = 0; tries < 8 && !obj; ++tries) {
                Slot t = slots[pick(r, slots.size())];
                if (t.value->is_object()) obj = t.value;
            }
            if (!obj || vocab.keys.empty()) return LLVMFuzzerMutate(data, size, max_size);
            (*obj)[vocab.keys[pick(r, vocab.keys.size())]] = hostile_value(r, vocab);
            break;
        }
        case 2: {  // a key written twice, the second time with another value
            for (int tries = 0; tries < 8 && !twice; ++tries) {
                Slot t = slots[pick(r, slots.size())];
                if (t.value->is_object() && !t.value->empty()) twice = t.value;
            }
            second = hostile_value(r, vocab);
            break;
        }
        case 3: {  // a value buried under deep nesting (the readers' depth limit is 256)
            const size_t levels = 200 + pick(r, 200);
            nlohmann::json v = *s.value;
            const bool objects = pick(r, 2);
            for (size_t i = 0; i < levels; ++i)
                v = objects ? nlohmann::json{{"a", std::move(v)}}
                            : nlohmann::json::array({std::move(v)});
            *s.value = std::move(v);
            break;
        }
        case 4:  // an array element repeated (counts that grow)
            if (s.parent && s.parent->is_array()) {
                const size_t copies = 1 + pick(r, 64);
                const nlohmann::json copy = *s.value;  // push_back may move the elements
                for (size_t i = 0; i < copies; ++i) s.parent->push_back(copy);
            } else {
                *s.value = nlohmann::json::array({*s.value, *s.value});
            }
            break;
        case 5:  // a number moved to a neighbour or far away (indices, counts, offsets)
            if (s.value->is_number_integer() || s.value->is_number_unsigned()) {
                const std::int64_t x = s.value->get<std::int64_t>();
                const std::int64_t moves[] = {
                    x + 1, x - 1, -x, x * 2 + 1, std::int64_t(1) << 31, std::int64_t(1) << 53};
                *s.value = moves[pick(r, 6)];
            } else if (s.value->is_number()) {
                const double x = s.value->get<double>();
                const double moves[] = {x * 1e30, x * 1e-30, -x, x + 1e-7, 0.0};
                *s.value = moves[pick(r, 5)];
            } else {
                *s.value = hostile_value(r, vocab);
            }
            break;
        case 6:  // a value removed
            if (s.parent && s.parent->is_object()) {
                for (auto it = s.parent->begin(); it != s.parent->end(); ++it)
                    if (&*it == s.value) {
                        s.parent->erase(it);
                        break;
                    }
            } else if (s.parent && s.parent->is_array()) {
                for (size_t i = 0; i < s.parent->size(); ++i)
                    if (&(*s.parent)[i] == s.value) {
                        s.parent->erase(i);
                        break;
                    }
            }
            break;
        default:  // glTF: shared children and cycles in the node graph
            if (!mutate_node_graph(doc, r)) *s.value = hostile_value(r, vocab);
            break;
    }
    std::string out;
    write(doc, twice, second, out);
    if (out.size() > max_size) return LLVMFuzzerMutate(data, size, max_size);
    std::memcpy(data, out.data(), out.size());
    return out.size();
}

}  // namespace nt_fuzz
