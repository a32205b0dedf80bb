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
use pyo3::types::{PyCapsule, PyList};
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
    /// list; a missing value is NaN in a float column, None in a list).
    fn column<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let Some((index, field)) = self.schema.column_with_name(name) else {
            return Err(crate::errors::value(format!(
                "no column `{name}`; the columns are {}",
                self.column_names().join(", ")
            )));
        };
        let arrays: Vec<&ArrayRef> = self.batches.iter().map(|b| b.column(index)).collect();
        macro_rules! numbers {
            ($t:ty, $n:ty) => {{
                let mut v: Vec<$n> = Vec::with_capacity(self.num_rows());
                for a in &arrays {
                    v.extend_from_slice(a.as_primitive::<$t>().values());
                }
                Ok(v.into_pyarray(py).into_any())
            }};
        }
        match field.data_type() {
            DataType::Float64 if arrays.iter().all(|a| a.null_count() == 0) => {
                numbers!(Float64Type, f64)
            }
            DataType::Float64 => {
                let v: Vec<f64> = arrays
                    .iter()
                    .flat_map(|a| a.as_primitive::<Float64Type>().iter())
                    .map(|x| x.unwrap_or(f64::NAN))
                    .collect();
                Ok(PyArray1::from_vec(py, v).into_any())
            }
            DataType::Float32 => numbers!(Float32Type, f32),
            DataType::Int8 => numbers!(Int8Type, i8),
            DataType::Int16 => numbers!(Int16Type, i16),
            DataType::Int32 => numbers!(Int32Type, i32),
            DataType::Int64 => numbers!(Int64Type, i64),
            DataType::UInt8 => numbers!(UInt8Type, u8),
            DataType::UInt16 => numbers!(UInt16Type, u16),
            DataType::UInt32 => numbers!(UInt32Type, u32),
            DataType::UInt64 => numbers!(UInt64Type, u64),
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

/// The type a CSV column's fields fit: integers, floats, flags or text.
fn infer(fields: &[&str]) -> DataType {
    let present = || fields.iter().filter(|f| !f.is_empty());
    if present().all(|f| f.parse::<i64>().is_ok()) {
        DataType::Int64
    } else if present().all(|f| f.parse::<f64>().is_ok()) {
        DataType::Float64
    } else if present().all(|f| *f == "true" || *f == "false") {
        DataType::Boolean
    } else {
        DataType::Utf8
    }
}

/// A CSV file the project wrote (a header, then rows), as a table: each
/// column as integers, floats, flags or text, whichever all its fields
/// are; an empty field is a missing value.
pub fn csv_table(path: &Path) -> Result<Table, Box<dyn std::error::Error + Send + Sync>> {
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
        let t = infer(&values);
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
        fields.push(Field::new(name, t, array.null_count() > 0));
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
    let batches =
        ema_io::output::parquet_batches(bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let schema = match batches.first() {
        Some(b) => b.schema(),
        None => Arc::new(Schema::empty()),
    };
    Ok(Table::new(batches, schema))
}
