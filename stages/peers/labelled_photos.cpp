#include "peers/labelled_photos.hpp"

#include <fstream>
#include <regex>
#include <sstream>

#include "io/frame_source.hpp"

namespace headtrack::peers {

std::vector<LabelledPhoto> read_imglab(const std::filesystem::path& xml) {
  std::ifstream in(xml);
  if (!in) throw io::InputError("'" + xml.string() + "': cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<LabelledPhoto> out;
  const std::regex image_re("<image file='([^']+)'[^>]*>([\\s\\S]*?)</image>");
  const std::regex box_re("<box top='(-?\\d+)' left='(-?\\d+)' width='(\\d+)' height='(\\d+)'");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), image_re); it != std::sregex_iterator();
       ++it) {
    LabelledPhoto p;
    p.file = xml.parent_path() / (*it)[1].str();
    const std::string body = (*it)[2].str();
    for (auto b = std::sregex_iterator(body.begin(), body.end(), box_re); b != std::sregex_iterator(); ++b) {
      p.faces.emplace_back(std::stoi((*b)[2].str()), std::stoi((*b)[1].str()), std::stoi((*b)[3].str()),
                           std::stoi((*b)[4].str()));
    }
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace headtrack::peers
