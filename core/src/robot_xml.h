// The XML files about a robot that fmp reads beside its URDF loader (SRDF, spherized URDF):
// parsed with TinyXML, their <robot> root checked, errors naming the file and line.
#pragma once

#include <tinyxml.h>

#include <string>

#include "fmp/core/error.h"

namespace fmp {

/// Parses `text` into `doc` and returns its <robot> root. Throws fmp::Error naming `source`
/// (and the line of an XML error), or saying that `what` (e.g. "an SRDF") has no <robot> root.
inline const TiXmlElement& robotXmlRoot(TiXmlDocument& doc, const std::string& text,
                                        const std::string& source, const std::string& what) {
  doc.Parse(text.c_str());
  if (doc.Error()) {
    throw Error(source + ":" + std::to_string(doc.ErrorRow()) + ": XML error: " + doc.ErrorDesc());
  }
  const TiXmlElement* root = doc.RootElement();
  if (!root || root->ValueStr() != "robot")
    throw Error(source + ": expected " + what + " <robot> element at the top");
  return *root;
}

}  // namespace fmp
