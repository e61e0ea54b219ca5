"""FMUs derived from another by editing its modelDescription.xml inside a copy of the zip."""
from pathlib import Path
import xml.etree.ElementTree as ET
import zipfile


def variables(root, name=None):
    """The ScalarVariable elements (named name, or whose name starts with name + '[')."""
    found = root.find("ModelVariables").findall("ScalarVariable")
    if name is None:
        return found
    return [v for v in found if v.get("name") == name or v.get("name").startswith(name + "[")]


def remove(root, *names):
    for v in variables(root):
        if v.get("name") in names:
            root.find("ModelVariables").remove(v)


def set_attribute(root, name, attribute, value, on_type=False):
    """attribute = value on each element of name (on its <Real> child with on_type: unit=...)."""
    for v in variables(root, name):
        (v[0] if on_type else v).set(attribute, value)


def renamed(name, new):
    """An edit: the elements of array name renamed new[1], new[2], ..."""
    def edit(root):
        for v in variables(root, name):
            v.set("name", new + v.get("name")[len(name):])
    return edit


def rewrite(fmu, dest, edit):
    """A copy of fmu at dest whose modelDescription.xml is edit(root)'s; the outputs' indexes in
    <ModelStructure> are recomputed, so removing a variable leaves the rest consistent."""
    fmu, dest = Path(fmu), Path(dest)
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        edit(root)
        structure = root.find("ModelStructure")
        for element in list(structure):
            if element.tag == "Outputs":
                structure.remove(element)
        outputs = [i for i, v in enumerate(variables(root), 1) if v.get("causality") == "output"]
        if outputs:
            node = ET.Element("Outputs")
            node.extend(ET.Element("Unknown", index=str(i)) for i in outputs)
            structure.insert(0, node)
        with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
            for item in z.infolist():
                data = ET.tostring(root, encoding="utf-8", xml_declaration=True) \
                    if item.filename == "modelDescription.xml" else z.read(item)
                out.writestr(item, data)
    return dest
