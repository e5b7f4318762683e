#include "host/scene/scene_overrides.h"

#include <algorithm>

#include "host/common/errors.h"
#include "host/scene/scene.h"

namespace clshade {
namespace {

using nlohmann::json;

std::string shown(const json& j)
{
    std::string s = j.dump(-1, ' ', false, json::error_handler_t::replace);
    return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

} // namespace

std::vector<std::string> override_path(const std::string& key)
{
    std::vector<std::string> tokens;
    if (key.empty())
        throw input_error("override key \"\": expected a JSON pointer (\"/lights/0/position\") or a "
                          "dotted path (\"lights.0.position\")");
    if (key[0] == '/') {
        // RFC 6901: "/" separates, "~1" is "/" and "~0" is "~".
        std::string token;
        for (size_t i = 1; i <= key.size(); ++i) {
            if (i == key.size() || key[i] == '/') {
                tokens.push_back(token);
                token.clear();
            } else if (key[i] == '~') {
                if (i + 1 >= key.size() || (key[i + 1] != '0' && key[i + 1] != '1'))
                    throw input_error("override key \"", key, "\": \"~\" must be followed by 0 or 1 "
                                      "in a JSON pointer");
                token += key[++i] == '0' ? '~' : '/';
            } else {
                token += key[i];
            }
        }
    } else {
        size_t start = 0;
        while (true) {
            const size_t dot = key.find('.', start);
            tokens.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
            if (tokens.back().empty())
                throw input_error("override key \"", key, "\": empty field name, expected a dotted "
                                  "path such as \"lights.0.position\"");
            if (dot == std::string::npos)
                break;
            start = dot + 1;
        }
    }
    return tokens;
}

json apply_overrides(const json& document, const json& set, const std::string& where)
{
    json out = document;
    if (!set.is_object())
        throw input_error(where, ": got ", shown(set), ", expected an object of overrides");
    for (auto it = set.begin(); it != set.end(); ++it) {
        const std::string& key = it.key();
        const json& value = it.value();
        std::vector<std::string> tokens;
        try {
            tokens = override_path(key);
        } catch (const InputError& e) {
            throw input_error(where, ": ", e.what());
        }
        auto fail = [&](const std::string& at, const std::string& why) {
            throw input_error(where, ": \"", key, "\": ", at.empty() ? "the scene" : at, " ", why);
        };
        if (tokens.size() > 1 && tokens[0] == "lights" && out.is_object() && !out.contains("lights"))
            out["lights"] = default_lights_document(); // what the scene renders with
        json* node = &out;
        std::string at; // the path walked so far, for messages
        for (size_t i = 0; i < tokens.size(); ++i) {
            const std::string& t = tokens[i];
            const bool last = i + 1 == tokens.size();
            if (node->is_null())
                *node = json::object(); // a removed or null field: start it afresh
            if (node->is_object()) {
                if (last) {
                    if (value.is_null())
                        node->erase(t);
                    else
                        (*node)[t] = value;
                } else {
                    auto child = node->find(t);
                    if (child == node->end()) {
                        if (value.is_null())
                            break; // removing what is not there
                        node = &((*node)[t] = json::object());
                    } else {
                        node = &*child;
                    }
                }
            } else if (node->is_array()) {
                const size_t size = node->size();
                size_t index = size;
                const bool digits = !t.empty() && t.size() <= 9 &&
                                    std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; }) &&
                                    (t.size() == 1 || t[0] != '0');
                if (digits)
                    index = std::stoul(t);
                else if (t != "-")
                    fail(at, "is an array, expected an index from 0 to " + std::to_string(size) +
                                 " (or \"-\" to append), got \"" + t + "\"");
                if (last && index == size) {
                    if (!value.is_null())
                        node->push_back(value);
                } else if (index < size) {
                    if (last && value.is_null())
                        node->erase(index);
                    else if (last)
                        (*node)[index] = value;
                    else
                        node = &(*node)[index];
                } else {
                    fail(at, "has " + std::to_string(size) + " element" + (size == 1 ? "" : "s") +
                                 ", expected an index from 0 to " + std::to_string(size - (last ? 0 : 1)) +
                                 ", got " + t);
                }
            } else {
                fail(at, "is " + shown(*node) + ", expected an object or an array to set \"" + t + "\" in");
            }
            at += (at.empty() ? "" : ".") + t;
        }
    }
    return out;
}

json parse_override(const std::string& assignment, const std::string& option)
{
    const size_t eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
        throw input_error(option, ": got \"", assignment, "\", expected KEY=VALUE such as image.width=320 "
                          "or /lights/0/position=[1,2,3,1]");
    const std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
    try {
        override_path(key);
    } catch (const InputError& e) {
        throw input_error(option, ": ", e.what());
    }
    const json parsed = json::parse(value, nullptr, /*allow_exceptions=*/false);
    if (parsed.is_discarded())
        return {{key, value}};
    return {{key, parse_json_text(value, option + " " + key)}}; // refuses keys given twice
}

} // namespace clshade
