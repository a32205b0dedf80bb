//! `ema.Table`: Arrow record batches handed to Python through the Arrow
//! PyCapsule stream interface (`__arrow_c_stream__`), so pyarrow, polars
//! and others take them without a copy; and its columns as NumPy arrays.

use std::path::Path;
use std::sync::Arc;

use arrow_array::cast::AsArray;
use arrow_array::types::{
    Float32Type, Float64Type, Int8Type, Int16Type, Int32Type, Int64Type, UInt8Type, UInt16Type,
    UInt32Type, UInt64Type,
};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyCapsule, PyList};
use pyo3_arrow::PyTable;

/// A table of columns (Arrow record batches): `pyarrow.table(t)` and
/// `polars.DataFrame(t)` take it without a copy (the Arrow PyCapsule
/// stream interface); `t.column(name)` gives one column as a NumPy array.
#[pyclass(module = "ema", name = "Table", frozen)]
pub struct Table {
    batches: Vec<RecordBatch>,
    schema: SchemaRef,
}

impl Table {
    /// The table of `batches` (all of `schema`).
    pub fn new(batches: Vec<RecordBatch>, schema: SchemaRef) -> Self {
        Self { batches, schema }
    }

    /// The table of one batch.
    pub fn of(batch: RecordBatch) -> Self {
        let schema = batch.schema();
        Self::new(vec![batch], schema)
    }

    /// The number of rows.
    pub fn num_rows(&self) -> usize {
        self.batches.iter().map(RecordBatch::num_rows).sum()
    }
}

#[pymethods]
impl Table {
    /// The Arrow C stream of the table (the Arrow PyCapsule interface).
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyCapsule>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let table = Bound::new(
            py,
            PyTable::try_new(self.batches.clone(), self.schema.clone())?,
        )?;
        table.call_method1("__arrow_c_stream__", (requested_schema,))
    }

    /// The number of rows.
    #[getter(num_rows)]
    fn py_num_rows(&self) -> usize {
        self.num_rows()
    }

    /// The column names, in order.
    #[getter]
    fn column_names(&self) -> Vec<String> {
        self.schema
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect()
    }

    fn __len__(&self) -> usize {
        self.num_rows()
    }

    /// Pickled as an Arrow IPC stream (for multiprocessing, Dask).
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let mut bytes = Vec::new();
        {
            let mut w = arrow_ipc::writer::StreamWriter::try_new(&mut bytes, &self.schema)
                .map_err(|e| crate::errors::value(format!("cannot pickle the table: {e}")))?;
            for b in &self.batches {
                w.write(b)
                    .map_err(|e| crate::errors::value(format!("cannot pickle the table: {e}")))?;
            }
            w.finish()
                .map_err(|e| crate::errors::value(format!("cannot pickle the table: {e}")))?;
        }
        let from = py.import("ema._ema")?.getattr("_table_from_ipc")?;
        Ok((from, (PyBytes::new(py, &bytes),)))
    }

    fn __repr__(&self) -> String {
        let cols = self
            .schema
            .fields()
            .iter()
            .map(|f| format!("{}: {}", f.name(), f.data_type()))
            .collect::<Vec<_>>();
        format!(
            "ema.Table({} rows; {})",
            self.num_rows(),
            if cols.len() > 8 {
                format!("{}, ... ({} columns)", cols[..8].join(", "), cols.len())
            } else {
                cols.join(", ")
            }
        )
    }

    /// The column `name` as a NumPy array (numbers and flags; strings as a
    /// list; a missing number is NaN, in a float array, a missing string
    /// None).
    fn column<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let Some((index, field)) = self.schema.column_with_name(name) else {
            return Err(crate::errors::value(format!(
                "no column `{name}`; the columns are {}",
                self.column_names().join(", ")
            )));
        };
        let arrays: Vec<&ArrayRef> = self.batches.iter().map(|b| b.column(index)).collect();
        let nulls = arrays.iter().any(|a| a.null_count() > 0);
        // Whole numbers as they are; with a missing value, as floats with
        // NaN there (never a made-up 0).
        macro_rules! numbers {
            ($t:ty, $n:ty) => {{
                if nulls {
                    let v: Vec<f64> = arrays
                        .iter()
                        .flat_map(|a| a.as_primitive::<$t>().iter())
                        .map(|x| x.map_or(f64::NAN, |x| x as f64))
                        .collect();
                    Ok(v.into_pyarray(py).into_any())
                } else {
                    let mut v: Vec<$n> = Vec::with_capacity(self.num_rows());
                    for a in &arrays {
                        v.extend_from_slice(a.as_primitive::<$t>().values());
                    }
                    Ok(v.into_pyarray(py).into_any())
                }
            }};
        }
        match field.data_type() {
            DataType::Float64 => numbers!(Float64Type, f64),
            DataType::Float32 => numbers!(Float32Type, f32),
            DataType::Int8 => numbers!(Int8Type, i8),
            DataType::Int16 => numbers!(Int16Type, i16),
            DataType::Int32 => numbers!(Int32Type, i32),
            DataType::Int64 => numbers!(Int64Type, i64),
            DataType::UInt8 => numbers!(UInt8Type, u8),
            DataType::UInt16 => numbers!(UInt16Type, u16),
            DataType::UInt32 => numbers!(UInt32Type, u32),
            DataType::UInt64 => numbers!(UInt64Type, u64),
            DataType::Boolean if nulls => Err(crate::errors::value(format!(
                "column `{name}` has missing flags, which a NumPy bool array cannot hold: read \
                 it through pyarrow"
            ))),
            DataType::Boolean => {
                let v: Vec<bool> = arrays
                    .iter()
                    .flat_map(|a| a.as_boolean().iter())
                    .map(|x| x.unwrap_or(false))
                    .collect();
                Ok(PyArray1::from_vec(py, v).into_any())
            }
            DataType::Utf8 => {
                let v: Vec<Option<&str>> = arrays
                    .iter()
                    .flat_map(|a| a.as_string::<i32>().iter())
                    .collect();
                Ok(PyList::new(py, v)?.into_any())
            }
            other => Err(crate::errors::value(format!(
                "column `{name}` is of type {other}, which has no NumPy form here: read it \
                 through pyarrow"
            ))),
        }
    }
}

/// A table of the bytes of an Arrow IPC stream (what `Table.__reduce__`
/// writes).
#[pyfunction]
pub fn _table_from_ipc(bytes: &[u8]) -> PyResult<Table> {
    let bad =
        |e: arrow_schema::ArrowError| crate::errors::value(format!("not a pickled table: {e}"));
    let reader =
        arrow_ipc::reader::StreamReader::try_new(std::io::Cursor::new(bytes), None).map_err(bad)?;
    let schema = reader.schema();
    let batches = reader.collect::<Result<Vec<_>, _>>().map_err(bad)?;
    Ok(Table::new(batches, schema))
}

/// The columns of a CSV file that are not floats, by name: the others are
/// floats where their fields are numbers or empty, flags where they are
/// `true`/`false`, text otherwise.
pub type Kinds<'a> = &'a [(&'a str, DataType)];

/// The type of a column not in the file's [`Kinds`]: floats if every field
/// is a number or empty (an empty column too), flags, or text. Never
/// integers: a column of whole numbers in one file may hold fractions in
/// another, and a table's schema must not depend on its values.
fn infer(fields: &[&str]) -> DataType {
    let present = || fields.iter().filter(|f| !f.is_empty());
    if present().all(|f| f.parse::<f64>().is_ok()) {
        DataType::Float64
    } else if present().all(|f| *f == "true" || *f == "false") {
        DataType::Boolean
    } else {
        DataType::Utf8
    }
}

/// A CSV file the project wrote (a header, then rows), as a table: the
/// columns of `kinds` of their type, the others inferred ([`infer`]); an
/// empty field is a missing value.
pub fn csv_table(
    path: &Path,
    kinds: Kinds<'_>,
) -> Result<Table, Box<dyn std::error::Error + Send + Sync>> {
    let mut rdr = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut rows: Vec<csv::StringRecord> = Vec::new();
    for r in rdr.records() {
        rows.push(r.map_err(|e| format!("{}: {e}", path.display()))?);
    }
    let mut fields = Vec::with_capacity(header.len());
    let mut columns: Vec<ArrayRef> = Vec::with_capacity(header.len());
    for (i, name) in header.iter().enumerate() {
        let values: Vec<&str> = rows.iter().map(|r| r.get(i).unwrap_or("")).collect();
        let t = kinds
            .iter()
            .find(|(n, _)| n == name)
            .map_or_else(|| infer(&values), |(_, t)| t.clone());
        let some = |f: &&&str| !f.is_empty();
        let array: ArrayRef = match t {
            DataType::Int64 => Arc::new(
                values
                    .iter()
                    .map(|f| Some(f).filter(some).and_then(|f| f.parse::<i64>().ok()))
                    .collect::<Int64Array>(),
            ),
            DataType::Float64 => Arc::new(
                values
                    .iter()
                    .map(|f| Some(f).filter(some).and_then(|f| f.parse::<f64>().ok()))
                    .collect::<Float64Array>(),
            ),
            DataType::Boolean => Arc::new(
                values
                    .iter()
                    .map(|f| Some(f).filter(some).map(|f| *f == "true"))
                    .collect::<BooleanArray>(),
            ),
            _ => Arc::new(
                values
                    .iter()
                    .map(|f| Some(*f).filter(|f| !f.is_empty()))
                    .collect::<StringArray>(),
            ),
        };
        // Every column nullable: a table's schema must not depend on
        // whether this file happens to miss a value.
        fields.push(Field::new(name, t, true));
        columns.push(array);
    }
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), columns)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Table::new(vec![batch], schema))
}

/// A Parquet file the project wrote, as a table.
pub fn parquet_table(path: &Path) -> Result<Table, Box<dyn std::error::Error + Send + Sync>> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (schema, batches) =
        ema_io::output::parquet_table(bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Table::new(batches, schema))
}
