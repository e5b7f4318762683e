// Overrides of a scene document's fields: what batch jobs' "set" and render's --set give.
//
// An override key is a JSON pointer ("/lights/0/position") or a dotted path
// ("lights.0.position"); missing objects on the way are created, an array index must
// exist (or equal the length, or be "-", to append), and null removes the field. A key
// into "lights" of a document that gives none starts from the default lights
// (default_lights_document), so "lights.-" appends a light to them.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace clshade {

// The path an override key names, one token per level: "/a/0/b" (a JSON pointer, with
// ~0 and ~1 escapes) or "a.0.b" (split at the dots) give {"a", "0", "b"}. Throws
// InputError for an empty key, an empty level or a malformed escape.
std::vector<std::string> override_path(const std::string& key);

// Applies overrides (an object of key -> value, in key order, so "lights" comes before
// "lights.0.position") to a copy of `document`. `where` names them in messages
// ("jobs.json: jobs[3].set").
nlohmann::json apply_overrides(const nlohmann::json& document, const nlohmann::json& set,
                               const std::string& where);

// Parses a command line's "KEY=VALUE" (--set) into a one-key object of overrides: the key
// as above (checked), the value as JSON (keys given twice refused), or as a JSON string when
// it is not JSON ("shading.mode=vertex"). Throws InputError naming `option` when there is no
// "=", the key is malformed or the value's JSON repeats a key.
nlohmann::json parse_override(const std::string& assignment, const std::string& option);

} // namespace clshade
