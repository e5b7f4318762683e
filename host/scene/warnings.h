// Warnings: what an asset asks for that clshade can go without (an unknown MTL or OBJ
// statement, a missing mtllib file, a missing texture), collected while a scene is read
// and returned with it (Scene::warnings). The command prints each once on standard error,
// lists them in --stats and the batch manifest, and with --strict refuses the scene
// (to_error). Malformed values are not warnings: they stay InputErrors.
#pragma once

#include <cstddef>
#include <set>
#include <string>
#include <vector>

#include "host/common/errors.h"

namespace clshade {

struct Warning {
    std::string file;    // the asset that asks for it
    size_t line = 0;     // 1-based
    std::string message; // what is asked for: "map_Kd \"a.png\" (resolved as ...): no such file"
    std::string outcome; // what clshade does instead: "the map is left out"; may be empty

    // "FILE:LINE: MESSAGE, OUTCOME", as printed after "clshade: warning: ".
    std::string text() const { return where() + message + (outcome.empty() ? "" : ", " + outcome); }
    // "FILE:LINE: MESSAGE", as --strict refuses it.
    std::string refusal() const { return where() + message; }

private:
    std::string where() const { return file + ":" + std::to_string(line) + ": "; }
};

// Warnings in the order they were found, each kept once: a second warning with the same
// key (the same missing file, the same unknown statement of the same file) is dropped.
class Warnings {
public:
    void add(const std::string& key, Warning warning)
    {
        if (keys_.insert(key).second) {
            list_.push_back(std::move(warning));
            order_.push_back(key);
        }
    }
    // Adds `other`'s warnings (keys included) after these.
    void add_all(const Warnings& other)
    {
        for (size_t i = 0; i < other.list_.size(); ++i)
            add(other.order_[i], other.list_[i]);
    }
    bool empty() const { return list_.empty(); }
    const std::vector<Warning>& list() const { return list_; }
    // Each warning's text(), for --stats and the manifest.
    std::vector<std::string> texts() const
    {
        std::vector<std::string> out;
        for (const Warning& w : list_)
            out.push_back(w.text());
        return out;
    }
    // --strict: the error that refuses the scene, naming every warning.
    InputError to_error() const
    {
        std::string text;
        for (const Warning& w : list_)
            text += (text.empty() ? "" : "; ") + w.refusal();
        return input_error(text, " (--strict: warnings are errors)");
    }

private:
    std::vector<Warning> list_;
    std::vector<std::string> order_; // the key of each warning of list_
    std::set<std::string> keys_;
};

} // namespace clshade
