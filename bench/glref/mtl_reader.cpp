// See mtl_reader.h.
#include "mtl_reader.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace glref {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s)
{
    for (char& c : s)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// The line without a '#' comment that starts a token, split at white space.
std::vector<std::string> tokensOf(const std::string& line)
{
    std::string text = line;
    for (size_t i = 0; i < text.size(); ++i) {
        if (text[i] == '#' && (i == 0 || std::isspace(static_cast<unsigned char>(text[i - 1])))) {
            text.resize(i);
            break;
        }
    }
    std::istringstream in(text);
    std::vector<std::string> out;
    for (std::string t; in >> t;)
        out.push_back(t);
    return out;
}

fs::path resolve(const fs::path& folder, const std::string& file)
{
    const fs::path p(file);
    return (p.is_absolute() ? p : folder / p).lexically_normal();
}

class MtlParser {
public:
    explicit MtlParser(const fs::path& file) : file_(file) {}

    MtlLibrary parse()
    {
        std::ifstream in(file_);
        if (!in)
            throw InputError(file_.string() + ": cannot open the MTL file");
        MtlLibrary lib;
        lib.file = fs::absolute(file_).lexically_normal();
        std::string line;
        while (std::getline(in, line)) {
            ++lineNumber_;
            tokens_ = tokensOf(line);
            if (tokens_.empty())
                continue;
            key_ = lower(tokens_[0]);
            if (key_ == "newmtl") {
                if (tokens_.size() != 2)
                    fail("expected one material name");
                if (lib.find(tokens_[1]))
                    fail("\"" + tokens_[1] + "\" is already defined, expected a unique name");
                lib.materials.push_back(MtlMaterial{});
                lib.materials.back().name = tokens_[1];
                continue;
            }
            if (ignored().count(key_))
                continue;
            if (lib.materials.empty())
                fail("before any newmtl, expected newmtl NAME first");
            statement(lib.materials.back());
        }
        return lib;
    }

private:
    static const std::set<std::string>& ignored()
    {
        static const std::set<std::string> s = {"illum", "ni",  "tf",  "sharpness", "map_ka", "map_ks", "map_ns",
                                                "map_ke", "refl", "decal", "map_aat", "map_disp", "disp"};
        return s;
    }

    [[noreturn]] void fail(const std::string& what) const
    {
        throw InputError(file_.string() + ": line " + std::to_string(lineNumber_) + ": " + tokens_[0] + ": " + what);
    }

    // A finite number in [lo, hi]; `expected` says which, for the message.
    double number(const std::string& token, double lo, double hi, const char* expected) const
    {
        char* end = nullptr;
        const double d = std::strtod(token.c_str(), &end);
        if (token.empty() || *end != '\0' || !std::isfinite(d) || d < lo || d > hi)
            fail("got \"" + token + "\", expected " + expected);
        return d;
    }

    void statement(MtlMaterial& m)
    {
        const size_t args = tokens_.size() - 1;
        if (key_ == "ka" || key_ == "kd" || key_ == "ks" || key_ == "ke") {
            if (args != 1 && args != 3)
                fail("expected r [g b]");
            const char* colour = "a finite number >= 0";
            glm::dvec3 c(number(tokens_[1], 0, HUGE_VAL, colour));
            if (args == 3)
                c = {c.x, number(tokens_[2], 0, HUGE_VAL, colour), number(tokens_[3], 0, HUGE_VAL, colour)};
            (key_ == "ka" ? m.Ka : key_ == "kd" ? m.Kd : key_ == "ks" ? m.Ks : m.Ke) = c;
        } else if (key_ == "ns" || key_ == "d" || key_ == "tr") {
            if (args != 1)
                fail("expected one number");
            if (key_ == "ns") {
                m.Ns = number(tokens_[1], 0, 1e6, "a number from 0 to 1000000");
            } else {
                const double a = number(tokens_[1], 0, 1, "a number from 0 to 1");
                m.opacity = key_ == "d" ? a : 1 - a; // Tr is transparency
            }
        } else if (key_ == "map_kd" || key_ == "map_d" || key_ == "norm" || key_ == "map_bump" || key_ == "bump") {
            map(m);
        } else {
            fail("unknown statement, clshade-glref reads newmtl, Ka, Kd, Ks, Ke, Ns, d, Tr, map_Kd, map_d, norm, "
                 "map_bump, bump (and ignores illum, Ni, Tf, sharpness, map_Ka, map_Ks, map_Ns, map_Ke, refl, decal, "
                 "map_aat, map_Disp, disp)");
        }
    }

    // KEY [-bm m] [-clamp on|off] FILE NAME WITH SPACES
    void map(MtlMaterial& m)
    {
        size_t i = 1;
        double bm = 1;
        for (; i < tokens_.size() && tokens_[i][0] == '-'; i += 2) {
            if (i + 1 >= tokens_.size())
                fail("option " + tokens_[i] + " without a value");
            if (tokens_[i] == "-bm" && (key_ == "map_bump" || key_ == "bump")) {
                bm = number(tokens_[i + 1], std::nextafter(0.0, 1.0), HUGE_VAL, "a finite number > 0");
            } else if (tokens_[i] == "-clamp" && (tokens_[i + 1] == "on" || tokens_[i + 1] == "off")) {
                const bool clamp = tokens_[i + 1] == "on";
                if (m.clamp && *m.clamp != clamp)
                    fail("-clamp differs from the material's other map (one wrap mode a material)");
                m.clamp = clamp;
            } else {
                fail("option " + tokens_[i] + " " + tokens_[i + 1] + " is not implemented by clshade-glref");
            }
        }
        std::string name;
        for (; i < tokens_.size(); ++i)
            name += (name.empty() ? "" : " ") + tokens_[i];
        if (name.empty())
            fail("expected a file name");
        const fs::path file = resolve(file_.parent_path(), name);
        if (!fs::is_regular_file(file))
            fail("no such image file \"" + file.string() + "\"");
        if (key_ == "map_kd")
            m.mapKd = file;
        else if (key_ == "map_d")
            m.mapD = file;
        else if (key_ == "norm")
            m.norm = file;
        else {
            m.bump = file;
            m.bumpMultiplier = bm;
        }
    }

    fs::path file_;
    size_t lineNumber_ = 0;
    std::vector<std::string> tokens_;
    std::string key_;
};

} // namespace

const MtlMaterial* MtlLibrary::find(const std::string& name) const
{
    for (const MtlMaterial& m : materials)
        if (m.name == name)
            return &m;
    return nullptr;
}

MtlLibrary readMtl(const std::filesystem::path& file) { return MtlParser(file).parse(); }

ObjMaterials scanObjMaterials(const std::filesystem::path& obj)
{
    std::ifstream in(obj);
    if (!in)
        throw InputError(obj.string() + ": cannot open the mesh file");
    ObjMaterials out;
    std::string line, current;
    size_t number = 0;
    while (std::getline(in, line)) {
        ++number;
        const std::vector<std::string> t = tokensOf(line);
        if (t.empty())
            continue;
        if (t[0] == "mtllib") {
            if (t.size() < 2)
                throw InputError(obj.string() + ": line " + std::to_string(number) + ": mtllib without a file");
            for (size_t i = 1; i < t.size(); ++i)
                out.libraries.push_back(resolve(obj.parent_path(), t[i]));
        } else if (t[0] == "usemtl") {
            if (t.size() != 2)
                throw InputError(obj.string() + ": line " + std::to_string(number) + ": usemtl: expected one name");
            current = t[1];
        } else if (t[0] == "f") {
            out.faceMaterial.push_back(current);
        }
    }
    return out;
}

} // namespace glref
