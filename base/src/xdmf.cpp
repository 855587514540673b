#include "rheobed/base/xdmf.hpp"

#include "rheobed/base/format.hpp"

#include <sstream>
#include <string>

namespace rheobed::base::xdmf {
namespace {

std::string num(double v) {
  return format_double(v);
}

const char* precision(const std::string& number_type) {
  return number_type == "UChar" ? "1" : "8";
}

void data_item(std::ostringstream& x, const std::string& dims, const Field& f, const std::string& file) {
  x << "<DataItem Dimensions=\"" << dims << (f.components > 1 ? " " + std::to_string(f.components) : "")
    << "\" NumberType=\"" << f.number_type << "\" Precision=\"" << precision(f.number_type)
    << "\" Format=\"HDF\">" << file << ":" << f.dataset << "</DataItem>";
}

void header(std::ostringstream& x, const std::string& name) {
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n<Grid Name=\"" << name
    << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
}

void attributes(std::ostringstream& x, const std::vector<Field>& fields, const std::string& dims,
                const std::string& file, const char* center) {
  for (const Field& f : fields) {
    x << "  <Attribute Name=\"" << f.name << "\" AttributeType=\""
      << (f.components == 9 ? "Tensor" : (f.components == 3 ? "Vector" : "Scalar")) << "\" Center=\""
      << center << "\">";
    data_item(x, dims, f, file);
    x << "</Attribute>\n";
  }
}

}  // namespace

std::string grid_series(const std::string& name, const std::vector<Step>& steps,
                        const std::array<int, 3>& cells, double spacing_m,
                        const std::vector<Field>& cell_fields) {
  std::ostringstream x;
  header(x, name);
  std::ostringstream d;
  d << cells[2] << ' ' << cells[1] << ' ' << cells[0];
  for (const Step& s : steps) {
    x << " <Grid Name=\"step " << s.step << "\" GridType=\"Uniform\">\n  <Time Value=\"" << num(s.time_s)
      << "\"/>\n"
      << "  <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" << cells[2] + 1 << ' ' << cells[1] + 1
      << ' ' << cells[0] + 1 << "\"/>\n  <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n"
      << "   <DataItem Dimensions=\"3\" Format=\"XML\">0 0 0</DataItem>\n"
      << "   <DataItem Dimensions=\"3\" Format=\"XML\">" << num(spacing_m) << ' ' << num(spacing_m) << ' '
      << num(spacing_m) << "</DataItem>\n  </Geometry>\n";
    attributes(x, cell_fields, d.str(), s.file, "Cell");
    x << " </Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  return x.str();
}

std::string point_series(const std::string& name, const std::vector<Step>& steps,
                         const std::string& positions, const std::vector<Field>& fields) {
  std::ostringstream x;
  header(x, name);
  for (const Step& s : steps) {
    const std::string n = std::to_string(s.points);
    x << " <Grid Name=\"step " << s.step << "\" GridType=\"Uniform\">\n  <Time Value=\"" << num(s.time_s)
      << "\"/>\n"
      << "  <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\"/>\n"
      << "  <Geometry GeometryType=\"XYZ\">";
    data_item(x, n, {"x", positions, 3, "Float"}, s.file);
    x << "</Geometry>\n";
    attributes(x, fields, n, s.file, "Node");
    x << " </Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  return x.str();
}

}  // namespace rheobed::base::xdmf
