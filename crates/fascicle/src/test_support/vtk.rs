//! Test files of the VTK formats: the legacy layouts other writers produce, and a PolyData
//! surface in ASCII as OpenSim writes its geometry.

use crate::surface::TriMesh;

/// The capped box in the classic ASCII layout, with the group labels as CELL_DATA.
pub(crate) fn vtk_classic_ascii(m: &TriMesh) -> String {
    let mut s = String::from("# vtk DataFile Version 3.0\ncapped box\nASCII\nDATASET POLYDATA\n");
    s += &format!("POINTS {} double\n", m.vertices.len());
    for v in &m.vertices {
        s += &format!("{} {} {}\n", v.x, v.y, v.z);
    }
    s += &format!("POLYGONS {} {}\n", m.len(), 4 * m.len());
    for t in &m.triangles {
        s += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    s += &format!("POINT_DATA {}\nNORMALS n float\n", m.vertices.len());
    for _ in &m.vertices {
        s += "0 0 1\n";
    }
    s += &format!(
        "CELL_DATA {}\nSCALARS quality float 1\nLOOKUP_TABLE default\n",
        m.len()
    );
    for _ in &m.triangles {
        s += "0.5\n";
    }
    s += "SCALARS label int 1\nLOOKUP_TABLE default\n";
    for g in &m.face_groups {
        s += &format!("{}\n", 10 * g);
    }
    s
}

fn be_f32(out: &mut Vec<u8>, x: f64) {
    out.extend((x as f32).to_be_bytes());
}

/// The capped box in the version 5.1 BINARY layout (OFFSETS/CONNECTIVITY as int64), with
/// a METADATA block and a FIELD array of labels.
pub(crate) fn vtk_binary_5_1(m: &TriMesh) -> Vec<u8> {
    let mut b = b"# vtk DataFile Version 5.1\nbox\nBINARY\nDATASET POLYDATA\n".to_vec();
    b.extend(format!("POINTS {} float\n", m.vertices.len()).bytes());
    for v in &m.vertices {
        for x in v.to_array() {
            be_f32(&mut b, x);
        }
    }
    b.extend(b"\nMETADATA\nINFORMATION 0\n\n");
    b.extend(
        format!(
            "POLYGONS {} {}\nOFFSETS vtktypeint64\n",
            m.len() + 1,
            3 * m.len()
        )
        .bytes(),
    );
    for i in 0..=m.len() {
        b.extend((3 * i as i64).to_be_bytes());
    }
    b.extend(b"\nCONNECTIVITY vtktypeint64\n");
    for t in &m.triangles {
        for &v in t {
            b.extend(i64::from(v).to_be_bytes());
        }
    }
    b.extend(
        format!(
            "\nCELL_DATA {}\nFIELD FieldData 2\nweight 1 {} double\n",
            m.len(),
            m.len()
        )
        .bytes(),
    );
    for _ in &m.triangles {
        b.extend(1.0f64.to_be_bytes());
    }
    b.extend(format!("\nregion 1 {} unsigned_char\n", m.len()).bytes());
    for &g in &m.face_groups {
        b.push(g as u8);
    }
    b.push(b'\n');
    b
}

/// A PolyData surface of two triangles as one strip, in ASCII, as OpenSim writes geometry.
pub(crate) const ASCII_VTP: &str = r#"<?xml version="1.0"?>
<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">
  <PolyData>
    <Piece NumberOfPoints="4" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="1" NumberOfPolys="0">
      <PointData Normals="Normals">
        <DataArray type="Float32" Name="Normals" NumberOfComponents="3" format="ascii">
          0 0 1 0 0 1 0 0 1 0 0 1
        </DataArray>
      </PointData>
      <Points>
        <DataArray type="Float32" NumberOfComponents="3" format="ascii">
          0 0 0  1 0 0  0 1 0  1 1 0
        </DataArray>
      </Points>
      <Strips>
        <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
        <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
      </Strips>
    </Piece>
  </PolyData>
</VTKFile>
"#;
