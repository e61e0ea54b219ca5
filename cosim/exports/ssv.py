"""SSP 1.0 parameter sets (SystemStructureParameterValues): one <ssv:ParameterSet> of scalar
start values, written inline in a component's binding or as a stand-alone .ssv file
(docs/platforms.md#other-importers)."""
from xml.sax.saxutils import quoteattr

SSV_NAMESPACE = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


def _value(v):
    if isinstance(v, bool):
        return f'<ssv:Boolean value="{"true" if v else "false"}"/>'
    # repr: the shortest text that reads back as the same double in every importer
    return f'<ssv:Real value="{float(v)!r}"/>'


def parameter_set(name, values, indent="", namespace=False):
    """The <ssv:ParameterSet> of {scalar name: value}, each line led by `indent`; with
    namespace=True it declares the ssv prefix itself (a file's root element)."""
    xmlns = f' xmlns:ssv="{SSV_NAMESPACE}"' if namespace else ""
    lines = [f'{indent}<ssv:ParameterSet{xmlns} version="1.0" name={quoteattr(name)}>',
             f"{indent}  <ssv:Parameters>"]
    lines += [f"{indent}    <ssv:Parameter name={quoteattr(k)}>{_value(v)}</ssv:Parameter>"
              for k, v in values.items()]
    lines += [f"{indent}  </ssv:Parameters>", f"{indent}</ssv:ParameterSet>"]
    return "\n".join(lines)


def ssv_document(name, values):
    """A .ssv file holding one parameter set."""
    return f'<?xml version="1.0" encoding="UTF-8"?>\n{parameter_set(name, values, namespace=True)}\n'
